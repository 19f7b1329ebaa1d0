"""One-axis envelope runs: simulate sampled scenarios, the plant once.

:func:`simulate` runs one-axis scenarios (fdi/vocabulary.py, their conditions drawn by
fdi/scenarios/envelope.py) of diagrams/fdi/envelope_axis.yaml as one batched, cached run
(fdi/scenarios/sweep.py) and keeps the 6-s signals the detectors read; the studies run
every detector on them by replay (fdi/studies/replays.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from acsflow.fdi.plant import AXES
from acsflow.fdi.scenarios import parameters
from acsflow.fdi.scenarios.envelope import AXIS_DIAGRAM, sample
from acsflow.fdi.scenarios.sweep import simulate as sweep_simulate
from acsflow.fdi.vocabulary import Conditions, Fault, Scenario

DIAGRAM = AXIS_DIAGRAM
SIGNALS = ("command_avg.y", "clipped_avg.y", "torque_avg.y", "wheel.speed", "setpoint.angle",
           "body.angle", "dump.torque")
FAULT_SIGNALS = SIGNALS + ("wheel.current", "faults.v_bus", "faults.i_max")
"""The fault runs also keep what tells when a fault takes effect (envelope_eval)."""


def simulate(scenarios: list[Scenario], duration_min: float, label: str = "envelope",
             progress: bool = False, refresh: bool = False, signals=SIGNALS):
    """Batched, cached simulation of ``scenarios`` (fdi/scenarios/sweep.py Sweep, 6-s samples)."""
    cases = parameters.batch(scenarios, parameters.one_axis, duration_min)
    return sweep_simulate(DIAGRAM, cases, duration_min * 60.0, signals=signals, label=label,
                          progress=progress, refresh=refresh)


def healthy(conditions: list[Conditions]) -> list[Scenario]:
    """A fault-free one-axis scenario per axis conditions (the diagram's noise seed)."""
    return [Scenario((c,)) for c in conditions]


THESIS_FAULTS = (("vbus", 0.0), ("vbus", 0.5), ("vbus", 2.0), ("vbus", 3.0), ("vbus", 4.0),
                 ("current", 0.1), ("current", 0.2), ("current", 0.3), ("current", 0.4))
"""The detectable fault classes of thesis section 4.1 (8 -> x V, 1 -> x A)."""


def with_fault(c: Conditions, kind: str | None, value: float = 0.0,
               onset_min: float = 0.0) -> Scenario:
    """A scenario of ``c`` with one permanent fault (``kind`` 'vbus' or 'current') from
    ``onset_min``; None: fault-free."""
    faults = () if kind is None else (Fault(c.axis, kind, float(value), float(onset_min)),)
    return Scenario((c,), faults)


def onset_of(s: Scenario) -> float:
    """The onset of a scenario's first fault [min] (inf: fault-free)."""
    return min((f.onset_min for f in s.faults), default=np.inf)


def thesis_conditions() -> list[Conditions]:
    """Thesis conditions (section 4.1: 5 deg from t = 0, 25 rad/s, 23 degC, nominal
    disturbance, no sustained torque), one per axis."""
    return [Conditions(axis=a, setpoint_deg=5.0, changes_min=(), changes_deg=(), omega0=25.0,
                       temperature_c=23.0, bias=0.0, amplitude=0.0, phase=0.0,
                       sigma_factor=1.0, momentum_dump=True) for a in AXES]


def thesis_fault_scenarios(onset_min: float = 100.0) -> list[Scenario]:
    """Every axis's thesis conditions x THESIS_FAULTS at ``onset_min``."""
    base = thesis_conditions()
    out = [with_fault(b, k, v, onset_min) for b in base for k, v in THESIS_FAULTS]
    # 1 -> 0.4 A binds only above 25.0 rad/s (reaction_wheel.md 1.7): also at 30 rad/s
    return out + [with_fault(replace(b, omega0=30.0), "current", 0.4, onset_min) for b in base]


def within(c: Conditions, duration_min: float) -> Conditions:
    """``c`` without the setpoint changes at or after ``duration_min``."""
    keep = [j for j, t in enumerate(c.changes_min) if t < duration_min]
    return replace(c, changes_min=tuple(c.changes_min[j] for j in keep),
                   changes_deg=tuple(c.changes_deg[j] for j in keep))


def envelope_fault_scenarios(env, n: int, seed: int, duration_min: float,
                             onset_range=(200.0, 600.0)) -> list[Scenario]:
    """``n`` envelope scenarios (seed ``seed``, ``duration_min`` long), each with one fault
    of THESIS_FAULTS (cycled) at an onset drawn from ``onset_range``."""
    rng = np.random.default_rng(seed + 1000)
    out = []
    for i, c in enumerate(sample(env, n, seed)):
        kind, value = THESIS_FAULTS[i % len(THESIS_FAULTS)]
        out.append(with_fault(within(c, duration_min), kind, value,
                              float(rng.uniform(*onset_range))))
    return out

