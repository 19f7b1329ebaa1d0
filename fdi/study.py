"""The one-axis FDI studies of thesis section 4.1 on diagrams/setpoint.yaml.

Every study is a list of scenario overrides simulated as one cached batch (fdi/sweep.py),
the observer's residual computed offline from the logged signals (the same arithmetic as
the ATDNNObserver block: tests/fdi/test_observer.py) and the decision chain of
fdi/decision.py. Scenarios:

* threshold design: fault-free, setpoints 2.5-7.5 deg in 0.5 deg steps x initial wheel
  speeds 20, 25, 30 rad/s (Table 2.3) x seeds 1-3;
* false-alarm check: fault-free, every setpoint x seeds 4-13, each with an initial wheel
  speed drawn uniformly from 20-30 rad/s (reproducibly), never seen in the design;
* Tables 4.1-4.4: one fault at t = 100 min at 25 rad/s, seed 7;
* robustness (Table 4.5): fault-free at 3, 4, 5 deg with the motor ripple raised by
  10-100 % (the wheel's ``ripple_scale``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from acsflow.fdi import inputs, plant
from acsflow.fdi.datasets import TEMPERATURE_KEY
from acsflow.fdi.detectors import Confirmed, ConfirmedThresholds
from acsflow.fdi.sweep import ROOT, Sweep, simulate
from acsflow.fdi.thresholds import Thresholds, build, search_alphas

DIAGRAM = os.path.join(ROOT, "diagrams", "setpoint.yaml")
SETPOINTS = tuple(float(s) for s in np.arange(2.5, 7.51, 0.5))
SPEEDS = (20.0, 25.0, 30.0)
DESIGN_SEEDS = (1, 2, 3)
CHECK_SEEDS = tuple(range(4, 14))
FAULT_SEED = 7
ONSET_MIN = 100.0
FAULT_VALUES = {"vbus": (0.0, 0.5, 2.0, 3.0, 4.0, 5.0),
                "current": (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)}
"""Tables 4.1-4.4: V_bus 8 -> x V, current limit 1 -> x A."""
NOISE_STEPS = tuple(range(10, 101, 10))  # % ripple increase, Table 4.5
NOISE_SETPOINTS = (3.0, 4.0, 5.0)
NEVER = {"vbus": [[1e9, 1e9, 8.0]], "current": [[1e9, 1e9, 1.0]]}


def case(axis: str, setpoint_deg: float, omega0: float = 25.0, seed: int = 1,
         fault: tuple[str, float] | None = None, onset_min: float = ONSET_MIN,
         ripple_scale: float = 1.0, temperature_c: float = 23.0) -> dict:
    """Overrides of setpoint.yaml: ``axis``'s inertia and K_d, the trimmed start, one fault."""
    rows = dict(NEVER)
    if fault is not None:
        kind, value = fault
        rows[kind] = [[onset_min, 1e9, float(value)]]
    out = {"setpoint_deg": float(setpoint_deg), "vbus_faults": rows["vbus"],
           "current_faults": rows["current"], "inertia": plant.INERTIA[axis],
           "kd": plant.kd(axis), "omega0": float(omega0),
           TEMPERATURE_KEY: float(temperature_c), "seed": int(seed)}
    if ripple_scale != 1.0:
        out["axis/wheel.ripple_scale"] = float(ripple_scale)
    return out


def fault_of(case: dict) -> tuple[str, float] | None:
    """(kind, value) of a case built by :func:`case`, or None when it is fault-free."""
    for kind in ("vbus", "current"):
        row = case[f"{kind}_faults"][0]
        if row[0] < 1e9:
            return kind, float(row[2])
    return None


def design_cases(axis: str) -> list[dict]:
    return [case(axis, s, w, seed) for seed in DESIGN_SEEDS for w in SPEEDS for s in SETPOINTS]


def check_cases(axis: str) -> list[dict]:
    rng = np.random.default_rng(2026)
    return [case(axis, s, round(float(rng.uniform(20.0, 30.0)), 3), seed)
            for seed in CHECK_SEEDS for s in SETPOINTS]


def fault_cases(axis: str, kind: str) -> list[dict]:
    """Row-major: setpoint, then fault value (the thesis tables' layout)."""
    return [case(axis, s, 25.0, FAULT_SEED, (kind, v)) for s in SETPOINTS
            for v in FAULT_VALUES[kind]]


KNIFE_SPEEDS = (20.0, 22.5, 25.0, 27.5, 30.0)  # rad/s: 1 -> 0.4 A binds above 25.0


def knife_edge_cases(axis: str, value: float = 0.4) -> list[dict]:
    """Current 1 -> ``value`` A at t = 100 min over initial wheel speeds x setpoints: the
    limit binds only where the friction needs more current (reaction_wheel.md 1.7)."""
    return [case(axis, s, w, FAULT_SEED, ("current", value)) for w in KNIFE_SPEEDS
            for s in SETPOINTS]


def noise_cases(axis: str) -> list[dict]:
    return [case(axis, s, 25.0, FAULT_SEED, ripple_scale=1.0 + pct / 100.0)
            for pct in NOISE_STEPS for s in NOISE_SETPOINTS]


def run(cases: list[dict], label: str, cache_dir: str | None = None,
        progress: bool = True) -> Sweep:
    return simulate(DIAGRAM, cases, cache_dir=cache_dir, label=label, progress=progress)


# ----- residuals -----
def sweep_residual(observer, sw: Sweep, prefix: str = "axis/") -> np.ndarray:
    """(B, T) residual of ``observer`` (any ``residual_of``) on a one-axis sweep (signals
    of axis.yaml under ``prefix``), each case at its bearing temperature."""
    temps = np.array([c.get(TEMPERATURE_KEY, 23.0) for c in sw.cases])
    return observer.residual_of(sw[f"{prefix}command_avg.y"], sw[f"{prefix}torque_avg.y"],
                                sw[f"{prefix}wheel.speed"], temps, sw.sample_s,
                                sw.signals.get(f"{prefix}clipped_avg.y"))


@dataclass(frozen=True)
class Observer:
    """A residual generator for one axis: an ATDNN model, or None for the trivial baseline
    (6-s command minus the friction trim at the sample's mean speed, fdi/inputs.py: in closed
    loop a compensable fault shifts the steady command by what it takes away)."""

    name: str
    model: object | None = None

    def residual(self, sw: Sweep, prefix: str = "axis/") -> np.ndarray:
        return sweep_residual(self, sw, prefix)

    def residual_of(self, command, torque, speed, temperature_c=23.0,
                    sample_s: float = 6.0, clipped=None) -> np.ndarray:
        """Measured torque − estimate [N·m] (baseline: command − trim [V]) from (B, T)
        records of the 6-s command [V], torque [N·m] and sampled wheel speed [rad/s];
        ``sample_s`` is the records' period and ``clipped`` the 6-s average of the command
        clipped to ±5 V (both for the rivals, fdi/rivals.py)."""
        from acsflow.fdi.recall import recall

        temps = np.broadcast_to(np.asarray(temperature_c, float), command.shape[:1])
        if self.model is None:
            return inputs.exo("referenced", command, speed, temps)[..., 0]
        exo = inputs.exo(self.model.exo_input, command, speed, temps)
        return torque - recall(self.model, exo, exo0=self.model.u0)


def setpoints(sw: Sweep, prefix: str = "axis/") -> np.ndarray:
    return sw[f"{prefix}setpoint.angle"]


def design_thresholds(observer: Observer, design: Sweep, approach: str = "recall",
                      search: bool = True) -> Thresholds:
    """Curves from the design runs: the thesis's approach (window, α), the std floored by
    the pooled steady spread (fdi/thresholds.py), α searched for no false alarm on the
    design runs x 1.25 and never below the thesis's values when ``search``. A confirmed
    pair (fdi/detectors.py) gets curves for each of its two generators."""
    if isinstance(observer, Confirmed):
        return ConfirmedThresholds(*(design_thresholds(o, design, approach, search)
                                     for o in (observer.primary, observer.confirmer)))
    r, sp = observer.residual(design), setpoints(design)
    th = build(r, sp, approach=approach, sample_s=design.sample_s, steady_min=60.0)
    if search:
        found = search_alphas(th, r, sp, margin=1.25)
        th = th.with_alphas(max(found.alpha_upper, th.alpha_upper),
                            min(found.alpha_lower, th.alpha_lower))
    return th


def false_alarms(observer: Observer, th: Thresholds, sw: Sweep) -> np.ndarray:
    """(B,) bool: a fault flag anywhere in a fault-free run."""
    return th.decide(observer.residual(sw), setpoints(sw), sw.time_min).flag.any(axis=1)
