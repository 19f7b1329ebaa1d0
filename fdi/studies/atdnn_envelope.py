"""Threshold curves of the ATDNN trained over the operating envelope (docs/envelope.md 8).

The network (models/AXIS_envelope.npz, ``acsflow fdi train --data envelope_sampled
--input referenced``) decides with curves designed like the physics detector's 20-min rule
and the other envelope-designed rivals (``@env``, fdi/studies/envelope_detectors.py): on the
fault-free design runs of fdi/scenarios/envelope.yaml (seed 1, the axis's 4 runs), the
thesis's recall approach, α searched for no flag x 1.25, the band at least ±1e-4 N·m.
``acsflow fdi atdnn-envelope`` (:func:`write_curves`) writes models/AXIS_envelope_thresholds.npz,
which diagrams/fdi/detectors/atdnn_envelope.yaml loads.
"""

from __future__ import annotations

import os

from acsflow.fdi import plant
from acsflow.fdi.observers.detectors import SPEC
from acsflow.fdi.studies import envelope_detectors

NAME = "atdnn_envelope"


def curves_path(axis: str, folder: str = envelope_detectors.MODELS) -> str:
    return os.path.join(folder, SPEC[NAME].curves.format(axis=axis))


def write_curves(folder: str = envelope_detectors.MODELS) -> list[str]:
    """The envelope ATDNN's curves of every axis written into ``folder``; what was
    written, as lines (``acsflow fdi atdnn-envelope``)."""
    out = []
    for axis in plant.AXES:
        th = envelope_detectors.envelope_curves(NAME, axis)
        th.save(curves_path(axis, folder))
        out.append(f"{axis}: alpha {th.alpha_upper:g}/{th.alpha_lower:g}, std floor "
                   f"{th.std_floor:.3g} N*m, window {th.window} -> {curves_path(axis, folder)}")
    return out
