"""Monte Carlo FDI campaign: random fault schedules and their scoring (pure numpy).

Times in min from the start of the record, V_bus in V, current limits in A. A drawn
:class:`~acsflow.fdi.vocabulary.Scenario` has the three axes' setpoint steps and wheel
speeds and its faults (magnitude classes: fdi/vocabulary.py CLASSES); its diagram
parameters are fdi/scenarios/parameters.py's (acs.yaml: ``acs``; one axis of
fdi/axis.yaml: :func:`axis_scenario` then ``one_axis``). ``score`` grades declarations,
e.g. ``events_from_decision`` per axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from acsflow.fdi.plant import AXES
from acsflow.fdi.vocabulary import CLASSES, KINDS, Conditions, Fault, Scenario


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
        seed = int(rng.integers(2**30))
        setpoints = [float(rng.uniform(*setpoint_range_deg)) for _ in AXES]
        speeds = [float(rng.uniform(*omega0_range)) for _ in AXES]
        axes = tuple(Conditions(a, setpoint_deg=sp, omega0=w)
                     for a, sp, w in zip(AXES, setpoints, speeds, strict=True))
        out.append(Scenario(axes, tuple(faults), seed, float(duration_min)))
    return out


def axis_scenario(scenario: Scenario, axis: str) -> Scenario:
    """The one-axis run of ``axis`` (fdi/axis.yaml): its conditions and faults, the noise
    seed ``3 * seed + axis index`` so the axes of a scenario get distinct noise."""
    from dataclasses import replace

    return replace(scenario, axes=(scenario.axis(axis),),
                   faults=tuple(f for f in scenario.faults if f.axis == axis),
                   seed=3 * scenario.seed + AXES.index(axis))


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
class CampaignScore:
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


def score(scenarios: list[Scenario], declared, grace_min: float = 60.0) -> CampaignScore:
    """Score ``declared[s]`` (Declarations) against the faults of ``scenarios[s]``.

    A fault is detected by a declaration on its axis in [onset, removal + grace_min]. A
    declaration matching no fault is a false alarm, counted per 1000 h of fault-free axis
    time (all axes, outside the fault windows). Isolation accuracy: the fraction, among
    declarations inside some fault's window on any axis, that match a fault on their own
    axis. Magnitude accuracy: the fraction of matched declarations with a class guess that
    name the matched fault's class. Empty ratios are NaN.
    """
    def window(f, d):
        return f.covers(d.time_min, grace_min)

    cells = {(k, m): [0, []] for k in KINDS for m in ("small", "medium", "large")}  # n, delays
    false_alarms, free_min, in_time, isolated, guessed, right = 0, 0.0, 0, 0, 0, 0
    for sc, decs in zip(scenarios, declared, strict=True):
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
            spans = sorted((f.onset_min, min(f.until_min() + grace_min, sc.duration_min))
                           for f in sc.faults if f.axis == a)
            covered, reach = 0.0, -np.inf
            for lo, hi in spans:
                covered += max(0.0, hi - max(lo, reach))
                reach = max(reach, hi)
            free_min += sc.duration_min - covered
    n_faults = sum(n for n, _ in cells.values())
    delays = [x for _, d in cells.values() for x in d]
    by_class = {key: (n, _ratio(len(d), n), *_stats(d)) for key, (n, d) in cells.items()}
    return CampaignScore(n_faults, _ratio(len(delays), n_faults), *_stats(delays), by_class,
                 false_alarms, free_min / 60.0, _ratio(1000.0 * false_alarms, free_min / 60.0),
                 _ratio(isolated, in_time), _ratio(right, guessed), in_time - isolated)
