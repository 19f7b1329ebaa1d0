"""Threshold curves of the ATDNN trained over the operating envelope (docs/envelope.md 8).

The network (models/AXIS_envelope.npz, ``acsflow fdi train --data envelope_sampled
--input referenced``) decides with curves designed like the physics detector's 20-min rule
and the other envelope-designed rivals (``@env``, fdi/studies/envelope_scores.py): on the
fault-free design runs of fdi/scenarios/envelope.yaml (seed 1, the axis's 4 runs), the
thesis's recall approach, α searched for no flag x 1.25, the band at least ±1e-4 N·m.
``python -m acsflow.fdi.studies.atdnn_envelope`` writes models/AXIS_envelope_thresholds.npz,
which diagrams/fdi/detectors/atdnn_envelope.yaml loads.
"""

from __future__ import annotations

import argparse
import os

from acsflow.fdi import plant
from acsflow.fdi.studies import envelope_scores

NAME = "atdnn_envelope"


def curves_path(axis: str, folder: str = envelope_scores.MODELS) -> str:
    return os.path.join(folder, f"{axis}_envelope_thresholds.npz")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=envelope_scores.MODELS)
    a = ap.parse_args(argv)
    for axis in plant.AXES:
        th = envelope_scores.envelope_curves(NAME, axis)
        th.save(curves_path(axis, a.out))
        print(f"{axis}: alpha {th.alpha_upper:g}/{th.alpha_lower:g}, std floor "
              f"{th.std_floor:.3g} N*m, window {th.window} -> {curves_path(axis, a.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
