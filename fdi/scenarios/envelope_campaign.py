"""Three-axis envelope scenarios with random overlapping faults (issue #15's campaign).

A case is a :class:`~acsflow.fdi.vocabulary.Scenario` of three envelope axis conditions
(fdi/scenarios/envelope.py, one per axis: setpoints and slews both ways, wheel speed of
either sign, sustained torque with momentum dumping, bearing temperature, disturbance
sigma) plus wheel faults on any axis (V_bus or current limit, small / medium / large
class, value uniform in the class: fdi/vocabulary.py CLASSES). Faults on one wheel do not
overlap each other; faults on different wheels overlap freely. Times in min.
:func:`parameters_of` gives the parameters of diagrams/fdi/campaign.yaml (its ``acs``
subsystem is diagrams/acs.yaml).
"""

from __future__ import annotations

import numpy as np

from acsflow.fdi.plant import AXES
from acsflow.fdi.scenarios import envelope, parameters
from acsflow.fdi.vocabulary import CLASSES, KINDS, Fault, Scenario

MAX_FAULTS = 3
"""Fault rows per wheel and kind in a batch (shorter lists are padded with rows that never
act): every batch has the same parameter shapes."""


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
        kind = KINDS[rng.integers(2)]
        lo, hi = list(CLASSES[kind].values())[rng.integers(3)]
        out.append(Fault(axis, kind, round(float(rng.uniform(lo, hi)), 3),
                         round(onset, 1), round(onset + length, 1)))
        start = onset + length + tail_min
    return out


def draw(env: envelope.Envelope, n: int, seed: int, settle_min: float = 60.0,
         tail_min: float = 60.0, length_min=(40.0, 300.0), counts=(0, 1, 2, 3),
         weights=(0.15, 0.35, 0.3, 0.2)) -> list[Scenario]:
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
        seed = int(rng.integers(2**30))
        out.append(Scenario(tuple(scen[3 * i:3 * i + 3]),
                            tuple(sorted(faults, key=lambda f: f.onset_min)), seed,
                            env.duration_min))
    return out


def parameters_of(cases: list[Scenario]) -> list[dict]:
    """Parameters of diagrams/fdi/campaign.yaml (acs.yaml's behind ``acs.``, the bearing
    temperatures at the top: wheels and detectors) of every case, schedules padded to the
    batch's longest, MAX_FAULTS rows per wheel and kind."""
    return parameters.batch(cases, parameters.acs, max(c.duration_min for c in cases),
                            rows=MAX_FAULTS, prefix="acs.")
