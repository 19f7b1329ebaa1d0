"""The one-axis FDI studies of thesis section 4.1, run on diagrams/fdi/axis.yaml.

Every study is a list of scenario overrides simulated as one cached batch (fdi/scenarios/sweep.py)
of the diagram with its detector in the loop (Figure 3.8): residual, moving average,
threshold comparator and 20-min decision are the blocks' (the logged ``detect.*``
signals, fdi/decision/views.py). Scenarios:

* threshold design: fault-free, setpoints 2.5-7.5 deg in 0.5 deg steps x initial wheel
  speeds 20, 25, 30 rad/s (Table 2.3) x seeds 1-3; the curves come from the logged
  filtered residuals (fdi/decision/thresholds.py), the detector running with blank curves of the
  approach's window;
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

from acsflow.fdi.decision import views
from acsflow.fdi.decision.thresholds import APPROACHES, Thresholds, blank, build, search_alphas
from acsflow.fdi.observers.detectors import Detector
from acsflow.fdi.scenarios import parameters, sweep
from acsflow.fdi.scenarios.sweep import simulate
from acsflow.fdi.signals import Sweep
from acsflow.fdi.vocabulary import Conditions, Fault, Scenario
from acsflow.runtime.manifest import REPO

DIAGRAM = os.path.join(REPO, "diagrams", "fdi", "axis.yaml")
SIGNALS = ("axis.angle", "axis.setpoint", "axis.wheel_speed", "axis/wheel.current",
           "axis/faults.i_max", "axis/faults.v_bus", "detect.residual", "detect.since_min",
           *views.signals("detect."))
"""What the one-axis studies keep of diagrams/fdi/axis.yaml."""
SETPOINTS = tuple(float(s) for s in np.arange(2.5, 7.51, 0.5))
"""The thesis's setpoints, deg (Tables 4.1-4.4's rows)."""


@dataclass(frozen=True)
class Grid:
    """A one-axis study grid: setpoints [deg], the design runs' initial wheel speeds
    [rad/s] (Table 2.3), the noise seeds of the design and of the false-alarm check runs,
    the robustness runs' ripple increases [%] (Table 4.5) and setpoints [deg]."""

    setpoints: tuple = SETPOINTS
    speeds: tuple = (20.0, 25.0, 30.0)
    design_seeds: tuple = (1, 2, 3)
    check_seeds: tuple = tuple(range(4, 14))
    noise_steps: tuple = tuple(range(10, 101, 10))
    noise_setpoints: tuple = (3.0, 4.0, 5.0)


THESIS = Grid()
"""The thesis's grid (section 4.1), every study's default."""
FAULT_SEED = 7
ONSET_MIN = 100.0
FAULT_VALUES = {"vbus": (0.0, 0.5, 2.0, 3.0, 4.0, 5.0),
                "current": (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)}
"""Tables 4.1-4.4: V_bus 8 -> x V, current limit 1 -> x A."""


def case(axis: str, setpoint_deg: float, omega0: float = 25.0, seed: int = 1,
         fault: tuple[str, float] | None = None, onset_min: float = ONSET_MIN,
         ripple_scale: float = 1.0, temperature_c: float = 23.0) -> Scenario:
    """A one-axis scenario of fdi/axis.yaml: the setpoint step at t = 0, the trimmed start,
    one permanent fault (kind, value) from ``onset_min`` (fault lists of different lengths
    batch as they are: FaultSchedule)."""
    faults = () if fault is None else (Fault(axis, fault[0], float(fault[1]), float(onset_min)),)
    return Scenario((Conditions(axis, setpoint_deg=float(setpoint_deg), omega0=float(omega0),
                                temperature_c=float(temperature_c)),),
                    faults, int(seed), ripple_scale=float(ripple_scale))


def fault_of(case: dict) -> tuple[str, float] | None:
    """(kind, value) of the first fault row in a run's parameters (a Sweep's case), or
    None when it is fault-free."""
    for kind in ("vbus", "current"):
        if case[f"{kind}_faults"]:
            return kind, float(case[f"{kind}_faults"][0][2])
    return None


def design_cases(axis: str, grid: Grid = THESIS) -> list[Scenario]:
    return [case(axis, s, w, seed) for seed in grid.design_seeds for w in grid.speeds
            for s in grid.setpoints]


def check_cases(axis: str, grid: Grid = THESIS) -> list[Scenario]:
    rng = np.random.default_rng(2026)
    return [case(axis, s, round(float(rng.uniform(20.0, 30.0)), 3), seed)
            for seed in grid.check_seeds for s in grid.setpoints]


def fault_cases(axis: str, kind: str, grid: Grid = THESIS) -> list[Scenario]:
    """Row-major: setpoint, then fault value (the thesis tables' layout)."""
    return [case(axis, s, 25.0, FAULT_SEED, (kind, v)) for s in grid.setpoints
            for v in FAULT_VALUES[kind]]


KNIFE_SPEEDS = (20.0, 22.5, 25.0, 27.5, 30.0)  # rad/s: 1 -> 0.4 A binds above 25.0


def knife_edge_cases(axis: str, value: float = 0.4, grid: Grid = THESIS) -> list[Scenario]:
    """Current 1 -> ``value`` A at t = 100 min over initial wheel speeds x setpoints: the
    limit binds only where the friction needs more current (reaction_wheel.md 1.7)."""
    return [case(axis, s, w, FAULT_SEED, ("current", value)) for w in KNIFE_SPEEDS
            for s in grid.setpoints]


def noise_cases(axis: str, grid: Grid = THESIS) -> list[Scenario]:
    return [case(axis, s, 25.0, FAULT_SEED, ripple_scale=1.0 + pct / 100.0)
            for pct in grid.noise_steps for s in grid.noise_setpoints]


def run(cases: list[Scenario], label: str, detector: Detector, axis: str, curves,
        duration_s: float | None = None, cache_dir: str | None = None,
        progress: bool = True) -> Sweep:
    """The scenarios on diagrams/fdi/axis.yaml with ``detector`` in the loop, deciding with
    the threshold-curve file(s) ``curves`` (cached); ``duration_s`` None: the diagram's."""
    slot = detector.overrides(axis, curves)
    end_min = parameters.diagram_minutes(DIAGRAM) if duration_s is None else duration_s / 60.0
    return simulate(DIAGRAM, [{**parameters.one_axis(c, end_min), **slot} for c in cases],
                    duration_s, signals=SIGNALS,
                    cache_dir=cache_dir, label=f"{label}_{detector.name.replace('&', '+')}",
                    progress=progress)


def decided(sw: Sweep) -> views.AxisView:
    """The in-loop decisions of a one-axis sweep."""
    return views.view(sw, "detect.")


def design_thresholds(detector: Detector, axis: str, approach: str = "recall",
                      search: bool = True, cases: list[Scenario] | None = None,
                      label: str | None = None, progress: bool = True, grid: Grid = THESIS):
    """Curves from the fault-free design runs (``cases``, default :func:`design_cases`):
    the thesis's approach (window, α), the std floored by the pooled steady spread
    (fdi/decision/thresholds.py), α searched for no false alarm on the design runs x 1.25 and never
    below the thesis's values when ``search`` (decision.yaml replayed on their logged
    residuals with each candidate). A confirmed pair gets curves for each of its
    generators (a tuple)."""
    if detector.confirmed:
        return tuple(design_thresholds(detector.part(i), axis, approach, search, cases,
                                       label, progress, grid) for i in range(2))
    design = run(cases or design_cases(axis, grid), label or f"design_{axis}_{approach}", detector,
                 axis, blank(APPROACHES[approach][0], sweep.CACHE_DIR), progress=progress)
    filtered, since = design["detect.filtered"], design["detect.since_min"]
    th = build(filtered, since, approach=approach, sample_s=design.sample_s, steady_min=60.0)
    if search:
        from acsflow.fdi.studies import replays

        found = search_alphas(th, replays.decision_flags(design["detect.residual"],
                                                         design["axis.setpoint"]), margin=1.25)
        th = th.with_alphas(max(found.alpha_upper, th.alpha_upper),
                            min(found.alpha_lower, th.alpha_lower))
    return th


def detector_curves(detector: Detector, axis: str, approach: str = "recall",
                    progress: bool = True, grid: Grid = THESIS):
    """(curves, their file) of ``detector`` on ``axis``, the right ones by default: the
    committed envelope-designed curves of the generators that have them (physics,
    physics_cusum, atdnn_envelope: DetectorSpec.committed) with the recall approach,
    else :func:`design_thresholds` saved by :func:`curves_file`. A pair: tuples."""
    if detector.confirmed:
        parts = [detector_curves(detector.part(i), axis, approach, progress, grid)
                 for i in range(2)]
        return tuple(p[0] for p in parts), tuple(p[1] for p in parts)
    committed = detector.committed_curves(axis) if approach == "recall" else None
    if committed is not None:
        return Thresholds.load(committed), committed
    th = design_thresholds(detector, axis, approach, progress=progress, grid=grid)
    return th, curves_file(th, f"{axis}_{detector.name}" + ("" if approach == "recall"
                                                            else f"_{approach}"))


def curves_file(th, name: str, folder: str | None = None):
    """``th`` saved as CACHE_DIR/curves_NAME.npz (a pair: _a, _b), for the diagrams."""
    folder = folder or sweep.CACHE_DIR
    os.makedirs(folder, exist_ok=True)
    if isinstance(th, tuple):
        return tuple(curves_file(t, f"{name}_{k}", folder) for t, k in zip(th, "ab", strict=True))
    path = os.path.join(folder, f"curves_{name}.npz")
    th.save(path)
    return path


def false_alarms(sw: Sweep) -> np.ndarray:
    """(B,) bool: a fault flag anywhere in a fault-free run."""
    return decided(sw).flag.any(axis=1)


def primary(th) -> Thresholds:
    """The curves that stand for a detector in plots and titles (a pair: its first)."""
    return th[0] if isinstance(th, tuple) else th
