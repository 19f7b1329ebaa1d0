"""Monte Carlo FDI campaign: random fault schedules, diagram overrides, scoring (pure numpy).

Times in min from the start of the record, V_bus in V, current limits in A. ``overrides``
gives the diagram overrides of a scenario (record length: ``load_diagram(..., duration=60 *
duration_min)``); ``score`` grades declarations, e.g. ``events_from_decision`` per axis.

Magnitude classes are our choice (they bracket the section 4.1 faults): V_bus small
4-5 V, medium 2-4 V, large < 2 V (nominal 8 V); current limit small 0.4-0.6 A, medium
0.2-0.4 A, large < 0.2 A (nominal 1 A). Lower bounds are inclusive, upper bounds exclusive
except the top of "small".
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from acsflow.fdi import plant
from acsflow.fdi.plant import AXES

KINDS = ("vbus", "current")
NOMINAL = {"vbus": 8.0, "current": 1.0}
CLASSES = {"vbus": {"large": (0.0, 2.0), "medium": (2.0, 4.0), "small": (4.0, 5.0)},
           "current": {"large": (0.0, 0.2), "medium": (0.2, 0.4), "small": (0.4, 0.6)}}
"""Magnitude class -> [low, high) of the faulty value per kind."""


def magnitude_class(kind: str, value: float) -> str:
    """'small' | 'medium' | 'large' for a faulty ``value`` (V or A) of ``kind``."""
    for name, (lo, hi) in CLASSES[kind].items():
        if lo <= value < hi or (name == "small" and value == hi):
            return name
    raise ValueError(f"{kind} value {value} is outside the magnitude classes {CLASSES[kind]}")


@dataclass(frozen=True)
class Fault:
    """One wheel fault: ``value`` (V or A) active for onset_min <= t < removal_min."""

    axis: str
    kind: str
    value: float
    onset_min: float
    removal_min: float

    def __post_init__(self):
        if self.axis not in AXES or self.kind not in KINDS or self.onset_min >= self.removal_min:
            raise ValueError(f"bad fault {self}")
        magnitude_class(self.kind, self.value)

    @property
    def magnitude(self) -> str:
        return magnitude_class(self.kind, self.value)


@dataclass(frozen=True)
class Scenario:
    """Noise ``seed``, per-axis setpoint step at t = 0 (deg) and initial wheel speed
    (rad/s), the faults, and the record length (min)."""

    seed: int
    setpoint_deg: dict[str, float]
    omega0: dict[str, float]
    faults: tuple[Fault, ...]
    duration_min: float


def draw_scenarios(n: int, rng_seed: int, duration_min: float = 480.0, settle_min: float = 60.0,
                   tail_min: float = 60.0, fault_len_min=(40.0, 150.0),
                   healthy_fraction: float = 0.25, two_fault_fraction: float = 0.4,
                   overlap_fraction: float = 0.5, setpoint_range_deg=(2.5, 7.5),
                   omega0_range=(20.0, 30.0)) -> list[Scenario]:
    """``n`` reproducible scenarios from ``np.random.default_rng(rng_seed)``.

    Each scenario is fault-free with probability ``healthy_fraction``, else has one fault
    or (probability ``two_fault_fraction``) two. A fault has a uniform random axis, kind,
    magnitude class, value within the class and length in ``fault_len_min``; it starts at
    or after ``settle_min`` and is removed at least ``tail_min`` before the end. Two faults
    overlap in time (then on different axes) with probability ``overlap_fraction``, else
    the second starts at least ``tail_min`` after the first is removed (any axis).
    """
    lo_len, hi_len = fault_len_min
    if duration_min < settle_min + 2 * (hi_len + tail_min) or not 0 < lo_len <= hi_len:
        raise ValueError("need 0 < fault_len_min[0] <= fault_len_min[1] and duration_min >= "
                         "settle_min + 2 * (fault_len_min[1] + tail_min)")
    rng = np.random.default_rng(rng_seed)
    p_one = (1 - healthy_fraction) * (1 - two_fault_fraction)
    out = []
    for _ in range(n):
        count = rng.choice(3, p=[healthy_fraction, p_one, 1 - healthy_fraction - p_one])
        length = rng.uniform(lo_len, hi_len, size=2)
        end = duration_min - tail_min  # latest removal
        overlap = count == 2 and rng.random() < overlap_fraction
        axes = rng.choice(AXES, size=2, replace=not overlap)
        if count == 2 and not overlap:
            slack = np.sort(rng.uniform(0, end - settle_min - length.sum() - tail_min, size=2))
            onsets = [settle_min + slack[0], settle_min + slack[1] + length[0] + tail_min]
        else:  # one fault, or two overlapping ones
            first = rng.uniform(settle_min, end - length[0])
            onsets = [first, rng.uniform(max(settle_min, first - length[1]),
                                         min(first + length[0], end - length[1]))]
        faults = []
        for axis, onset, dur in list(zip(axes, onsets, length, strict=True))[:count]:
            kind = KINDS[rng.integers(2)]
            lo, hi = list(CLASSES[kind].values())[rng.integers(3)]
            faults.append(Fault(str(axis), kind, float(rng.uniform(lo, hi)), float(onset),
                                float(onset + dur)))
        out.append(Scenario(int(rng.integers(2**30)),
                            {a: float(rng.uniform(*setpoint_range_deg)) for a in AXES},
                            {a: float(rng.uniform(*omega0_range)) for a in AXES},
                            tuple(faults), float(duration_min)))
    return out


def _rows(scenario: Scenario, axis: str, kind: str) -> list[list[float]]:
    return [[f.onset_min, f.removal_min, f.value] for f in scenario.faults
            if f.axis == axis and f.kind == kind]


def overrides(scenario: Scenario, axis: str | None = None) -> dict:
    """Diagram overrides of ``scenario`` (fault lists of any length: FaultSchedule batches
    them as they are).

    ``axis=None``: diagrams/acs.yaml (per-axis setpoints and fault lists, each wheel's
    omega0, whose friction trim the diagram derives, ``seed``). One axis:
    diagrams/fdi/axis.yaml (that axis' inertia, K_d, setpoint, faults, omega0) with
    the noise seed ``3 * seed + axis index``, so the axes of a scenario get distinct noise.
    """
    if axis is not None:
        w = scenario.omega0[axis]
        return {"setpoint_deg": scenario.setpoint_deg[axis],
                "vbus_faults": _rows(scenario, axis, "vbus"),
                "current_faults": _rows(scenario, axis, "current"),
                "inertia": plant.INERTIA[axis], "kd": plant.kd(axis), "omega0": w,
                "seed": 3 * scenario.seed + AXES.index(axis)}
    out: dict = {"seed": scenario.seed}
    for a in AXES:
        w = scenario.omega0[a]
        out |= {f"{a}_setpoint_deg": scenario.setpoint_deg[a],
                f"{a}_vbus_faults": _rows(scenario, a, "vbus"),
                f"{a}_current_faults": _rows(scenario, a, "current"),
                f"{a}_omega0": w}
    return out


class Declaration(NamedTuple):
    """A declared fault: axis, declaration time and excursion onset (min), class guess."""

    axis: str
    time_min: float
    onset_min: float
    magnitude: str | None = None


def events_from_decision(decision, b: int) -> list[tuple[float, float]]:
    """(time_min, onset_min) of each rising edge of ``decision.flag[b]``."""
    flag = np.asarray(decision.flag[b], bool)
    rising = np.flatnonzero(flag & ~np.concatenate(([False], flag[:-1])))
    return [(float(decision.time_min[k]), float(decision.onset_min[b, k])) for k in rising]


def _ratio(a: float, b: float) -> float:
    return a / b if b else np.nan


def _stats(delays: list[float]) -> tuple[float, float]:
    """Median and 90th percentile (NaN, NaN when empty)."""
    return (float(np.median(delays)), float(np.percentile(delays, 90))) if delays else (np.nan,) * 2


@dataclass(frozen=True)
class Score:
    """Campaign scores. Delays (min) are declaration - onset of the first declaration on
    the fault's axis in [onset, removal + grace]; p90 uses numpy's linear interpolation.
    ``by_class[(kind, magnitude)] = (faults, detection rate, median delay, p90 delay)``."""

    n_faults: int
    detection_rate: float
    median_delay_min: float
    p90_delay_min: float
    by_class: dict[tuple[str, str], tuple[int, float, float, float]]
    false_alarms: int
    fault_free_hours: float
    false_alarms_per_1000h: float
    isolation_accuracy: float
    magnitude_accuracy: float
    isolation_errors: int = 0
    """Declarations inside some fault's window on another wheel, none on their own."""

    def to_markdown(self) -> str:
        lines = ["| metric | value |", "|---|---|",
                 f"| faults | {self.n_faults} |",
                 f"| detection rate | {self.detection_rate:.3f} |",
                 f"| median / p90 delay (min) | {self.median_delay_min:.1f} / "
                 f"{self.p90_delay_min:.1f} |",
                 f"| false alarms per 1000 h | {self.false_alarms_per_1000h:.2f} "
                 f"({self.false_alarms} in {self.fault_free_hours:.0f} h) |",
                 f"| isolation accuracy | {self.isolation_accuracy:.3f} |",
                 f"| magnitude accuracy | {self.magnitude_accuracy:.3f} |", "",
                 "| kind | magnitude | faults | detection rate | median delay | p90 delay |",
                 "|---|---|---|---|---|---|"]
        for (kind, mag), (n, rate, med, p90) in self.by_class.items():
            lines.append(f"| {kind} | {mag} | {n} | {rate:.3f} | {med:.1f} | {p90:.1f} |")
        return "\n".join(lines) + "\n"


def score(scenarios: list[Scenario], declared, grace_min: float = 60.0) -> Score:
    """Score ``declared[s]`` (Declaration or tuples (axis, time_min, onset_min[, class]))
    against the faults of ``scenarios[s]``.

    A fault is detected by a declaration on its axis in [onset, removal + grace_min]. A
    declaration matching no fault is a false alarm, counted per 1000 h of fault-free axis
    time (all axes, outside the fault windows). Isolation accuracy: the fraction, among
    declarations inside some fault's window on any axis, that match a fault on their own
    axis. Magnitude accuracy: the fraction of matched declarations with a class guess that
    name the matched fault's class. Empty ratios are NaN.
    """
    def window(f, d):
        return f.onset_min <= d.time_min <= f.removal_min + grace_min

    cells = {(k, m): [0, []] for k in KINDS for m in ("small", "medium", "large")}  # n, delays
    false_alarms, free_min, in_time, isolated, guessed, right = 0, 0.0, 0, 0, 0, 0
    for sc, decs in zip(scenarios, declared, strict=True):
        decs = [Declaration(*d) for d in decs]
        for f in sc.faults:
            cell = cells[(f.kind, f.magnitude)]
            cell[0] += 1
            hits = [d.time_min - f.onset_min for d in decs if d.axis == f.axis and window(f, d)]
            cell[1] += [min(hits)] if hits else []
        for d in decs:
            mine = [f for f in sc.faults if f.axis == d.axis and window(f, d)]
            false_alarms += not mine
            if any(window(f, d) for f in sc.faults):
                in_time += 1
                isolated += bool(mine)
            if mine and d.magnitude is not None:
                guessed += 1
                right += any(d.magnitude == f.magnitude for f in mine)
        for a in AXES:
            spans = sorted((f.onset_min, min(f.removal_min + grace_min, sc.duration_min))
                           for f in sc.faults if f.axis == a)
            covered, reach = 0.0, -np.inf
            for lo, hi in spans:
                covered += max(0.0, hi - max(lo, reach))
                reach = max(reach, hi)
            free_min += sc.duration_min - covered
    n_faults = sum(n for n, _ in cells.values())
    delays = [x for _, d in cells.values() for x in d]
    by_class = {key: (n, _ratio(len(d), n), *_stats(d)) for key, (n, d) in cells.items()}
    return Score(n_faults, _ratio(len(delays), n_faults), *_stats(delays), by_class,
                 false_alarms, free_min / 60.0, _ratio(1000.0 * false_alarms, free_min / 60.0),
                 _ratio(isolated, in_time), _ratio(right, guessed), in_time - isolated)
