"""Three-axis envelope scenarios with random overlapping faults (issue #15's campaign).

A :class:`Case` is three envelope scenarios (fdi/scenarios/envelope.py, one per axis: setpoints
and slews both ways, wheel speed of either sign, sustained torque with momentum dumping,
bearing temperature, disturbance sigma) plus wheel faults on any axis (fdi/scenarios/campaign.py's
:class:`~acsflow.fdi.scenarios.campaign.Fault`: V_bus or current limit, small / medium /
large class, value uniform in the class). Faults on one wheel do not overlap each other;
faults on different wheels overlap freely. Times in min. :func:`overrides` gives the
parameters of diagrams/fdi/campaign.yaml (its ``acs`` subsystem is diagrams/acs.yaml).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from acsflow.fdi.plant import AXES
from acsflow.fdi.scenarios import campaign, envelope

MAX_FAULTS = 3
"""Fault rows per wheel and kind in a batch (shorter lists are padded with NEVER rows)."""
NEVER_ROW = {"vbus": [1e9, 1e9, 8.0], "current": [1e9, 1e9, 1.0]}
"""A fault row that never acts (onset beyond any record), nominal value."""


@dataclass(frozen=True)
class Case:
    """One three-axis scenario: ``axes`` (roll, pitch, yaw envelope scenarios), the
    ``faults``, the noise ``seed`` and the record length [min]."""

    seed: int
    axes: tuple
    faults: tuple
    duration_min: float


def _axis_faults(rng, axis: str, duration_min: float, settle_min: float, tail_min: float,
                 length_min: tuple, count: int) -> list:
    """``count`` faults on one wheel, in order, each at least ``tail_min`` after the
    previous one's removal (the grace window of the score), the last removed ``tail_min``
    before the end."""
    out, start = [], settle_min
    for i in range(count):
        length = float(rng.uniform(*length_min))
        room = duration_min - tail_min - start - length - (count - 1 - i) * (
            length_min[1] + tail_min)
        if room <= 0:
            break
        onset = start + float(rng.uniform(0.0, room))
        kind = campaign.KINDS[rng.integers(2)]
        lo, hi = list(campaign.CLASSES[kind].values())[rng.integers(3)]
        out.append(campaign.Fault(axis, kind, round(float(rng.uniform(lo, hi)), 3),
                                  round(onset, 1), round(onset + length, 1)))
        start = onset + length + tail_min
    return out


def draw(env: envelope.Envelope, n: int, seed: int, settle_min: float = 60.0,
         tail_min: float = 60.0, length_min=(40.0, 300.0), counts=(0, 1, 2, 3),
         weights=(0.15, 0.35, 0.3, 0.2)) -> list[Case]:
    """``n`` reproducible cases: the axes from ``envelope.sample(env, 3 n, seed)`` taken
    in threes, faults from ``np.random.default_rng(seed + 7919)``: per wheel a count from
    ``counts`` with ``weights``, each fault ``length_min`` long."""
    if len(counts) != len(weights) or max(counts) > MAX_FAULTS or abs(sum(weights) - 1) > 1e-9:
        raise ValueError(f"counts (at most {MAX_FAULTS}) and weights (summing to 1) must pair")
    scen = envelope.sample(env, 3 * n, seed, axes=AXES)
    rng = np.random.default_rng(seed + 7919)
    out = []
    for i in range(n):
        faults = []
        for axis in AXES:
            count = int(rng.choice(counts, p=weights))
            faults += _axis_faults(rng, axis, env.duration_min, settle_min, tail_min,
                                   tuple(length_min), count)
        out.append(Case(int(rng.integers(2**30)), tuple(scen[3 * i:3 * i + 3]),
                        tuple(sorted(faults, key=lambda f: f.onset_min)), env.duration_min))
    return out


def _rows(case: Case, axis: str, kind: str) -> list:
    rows = [[f.onset_min, f.removal_min, f.value] for f in case.faults
            if f.axis == axis and f.kind == kind]
    return rows + [list(NEVER_ROW[kind])] * (MAX_FAULTS - len(rows))


def overrides(case: Case, changes: int | None = None) -> dict:
    """Parameters of diagrams/fdi/campaign.yaml: acs.yaml's (``acs.`` prefix), the bearing
    temperatures (top level: wheels and detectors) and the noise ``seed``. ``changes``
    pads every setpoint schedule to that many changes (a batch needs equal shapes)."""
    axes = []
    for s in case.axes:
        faults = {f"{k}_faults": _rows(case, s.axis, k) for k in campaign.KINDS}
        axes.append(replace(s, faults=faults))
    acs = envelope.acs_overrides(axes)
    out = {"seed": case.seed}
    for key, value in acs.items():
        if key.endswith("_temperature_c"):
            out[key] = value
        else:
            out[f"acs.{key}"] = value
    if changes is not None:
        for a in AXES:
            t, d = out[f"acs.{a}_changes_min"], out[f"acs.{a}_changes_deg"]
            if len(t) > changes:
                raise ValueError(f"{a}: {len(t)} setpoint changes, more than {changes}")
            last = d[-1] if d else out[f"acs.{a}_setpoint_deg"]
            out[f"acs.{a}_changes_min"] = list(t) + [1e9 + k for k in range(changes - len(t))]
            out[f"acs.{a}_changes_deg"] = list(d) + [last] * (changes - len(t))
    return out


def batch_overrides(cases: list[Case]) -> list[dict]:
    """:func:`overrides` of every case, schedules padded to the batch's longest."""
    n = max(len(s.changes_min) for c in cases for s in c.axes)
    return [overrides(c, n) for c in cases]
