"""One-axis envelope runs: simulate sampled scenarios, compute every detector's residual.

:func:`simulate` runs scenarios (fdi/envelope.py) of diagrams/fdi/envelope_axis.yaml as one
batched, cached run (fdi/sweep.py) and keeps the 6-s signals the detectors read. The
residuals are computed offline from them, the same arithmetic as the detector blocks
(tests/fdi/test_envelope_observer.py checks the physics detector in the loop against it).
"""

from __future__ import annotations

import os

import numpy as np

from acsflow.fdi.envelope import Scenario
from acsflow.fdi.sweep import ROOT, simulate as sweep_simulate

DIAGRAM = os.path.join(ROOT, "diagrams", "fdi", "envelope_axis.yaml")
SIGNALS = ("command_avg.y", "clipped_avg.y", "torque_avg.y", "wheel.speed", "setpoint.angle",
           "body.angle", "dump.torque")


def batch_overrides(scenarios: list[Scenario]) -> list[dict]:
    """The scenarios' overrides with their setpoint schedules padded to one length (a
    batched run needs equal shapes): padding changes lie beyond any run (1e9 min) and
    repeat the last setpoint."""
    cases = [s.axis_overrides() for s in scenarios]
    n = max(len(c["changes_min"]) for c in cases)
    for c in cases:
        last = c["changes_deg"][-1] if c["changes_deg"] else c["setpoint_deg"]
        pad = n - len(c["changes_min"])
        c["changes_min"] = list(c["changes_min"]) + [1e9 + i for i in range(pad)]
        c["changes_deg"] = list(c["changes_deg"]) + [last] * pad
        for key in ("vbus_faults", "current_faults"):
            c[key] = [list(r) for r in c[key]]
    return cases


def simulate(scenarios: list[Scenario], duration_min: float, label: str = "envelope",
             progress: bool = False, refresh: bool = False):
    """Batched, cached simulation of ``scenarios`` (fdi/sweep.py Sweep, 6-s samples)."""
    return sweep_simulate(DIAGRAM, batch_overrides(scenarios), duration_min * 60.0,
                          signals=SIGNALS, label=label, progress=progress, refresh=refresh)


def interval_mean(speed: np.ndarray) -> np.ndarray:
    """(u[k] + u[k-1])/2 along the last axis, u[0] at the first sample (IntervalMean)."""
    out = np.array(speed, dtype=np.float64)
    out[..., 1:] = 0.5 * (speed[..., 1:] + speed[..., :-1])
    return out
