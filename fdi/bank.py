"""A bank of detectors over the attitude range 0-30 deg (thesis section 1.4, its future work).

The thesis proposes one observer per setpoint range, selected by the commanded attitude.
Here every range (0-10, 10-20, 20-30 deg) gets its own threshold curves, built like
fdi/study.py's from fault-free steps to setpoints inside that range; the network is
shared, because its input (the trim-referenced command, fdi/inputs.py) does not depend on
the attitude, only the size of the step's transient does: a 25-deg slew keeps the command
on its +-5 V rail for minutes and drives the wheel to 40 rad/s, a transient that the
thresholds of 2.5-7.5-deg steps flag as a fault 20.5 min after the step (measured). At each
sample the band of the range holding the current |setpoint| applies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from acsflow.fdi import study
from acsflow.fdi.decision import Decision, decide_band, minutes_since_change, moving_average
from acsflow.fdi.sweep import Sweep
from acsflow.fdi.thresholds import Thresholds

RANGES = ((0.0, 10.0), (10.0, 20.0), (20.0, 30.0))
"""Setpoint ranges (deg) of the bank."""


def setpoints(lo: float, hi: float) -> tuple[float, ...]:
    """The design/check setpoints of a range: 2.5 deg inside its ends, in 0.5-deg steps."""
    return tuple(float(s) for s in np.arange(lo + 2.5, hi - 2.5 + 1e-9, 0.5))


def design_cases(axis: str, lo: float, hi: float) -> list[dict]:
    return [study.case(axis, s, w, seed) for seed in study.DESIGN_SEEDS for w in study.SPEEDS
            for s in setpoints(lo, hi)]


def check_cases(axis: str, lo: float, hi: float) -> list[dict]:
    rng = np.random.default_rng(int(2026 + lo))
    return [study.case(axis, s, round(float(rng.uniform(20.0, 30.0)), 3), seed)
            for seed in study.CHECK_SEEDS for s in setpoints(lo, hi)]


FAULTS = (("vbus", 3.0), ("vbus", 4.0), ("vbus", 5.0), ("current", 0.3), ("current", 0.5))


def fault_cases(axis: str, lo: float, hi: float) -> list[dict]:
    return [study.case(axis, s, 25.0, study.FAULT_SEED, f) for s in setpoints(lo, hi)
            for f in FAULTS]


@dataclass(frozen=True)
class Bank:
    """Threshold curves per range; ``decide`` picks the range of the current setpoint."""

    ranges: tuple
    thresholds: tuple  # Thresholds per range

    def index(self, setpoint_rad: np.ndarray) -> np.ndarray:
        deg = np.abs(np.degrees(setpoint_rad))
        edges = np.array([hi for _, hi in self.ranges[:-1]])
        return np.searchsorted(edges, deg, side="right")

    def decide(self, residual: np.ndarray, setpoint: np.ndarray, time_min) -> Decision:
        th0 = self.thresholds[0]
        since = minutes_since_change(setpoint, th0.sample_s)
        pick = self.index(setpoint)
        filtered = moving_average(residual, th0.window)
        up, lo = np.empty_like(filtered), np.empty_like(filtered)
        for i, th in enumerate(self.thresholds):
            m = pick == i
            up[m] = np.interp(since[m], th.times_min, th.upper)
            lo[m] = np.interp(since[m], th.times_min, th.lower)
        return decide_band(filtered, up, lo, th0.sample_s, th0.persist_min, time_min)


def build(axis: str, observer: study.Observer, progress: bool = True) -> Bank:
    """The bank of ``observer`` on ``axis``: design runs per range (cached sweeps)."""
    ths = []
    for lo, hi in RANGES:
        design = study.run(design_cases(axis, lo, hi), _label("design", axis, lo),
                           progress=progress)
        ths.append(study.design_thresholds(observer, design))
    return Bank(RANGES, tuple(ths))


def evaluate(axis: str, observer: study.Observer, progress: bool = True) -> list[dict]:
    """Per range: false alarms on unseen fault-free runs with the bank and with the
    2.5-7.5-deg thresholds alone, and the faults declared (of the range's setpoints)."""
    bank = build(axis, observer, progress)
    single = bank.thresholds[0]
    rows = []
    for (lo, hi) in RANGES:
        check = study.run(check_cases(axis, lo, hi), _label("check", axis, lo),
                          progress=progress)
        faults = study.run(fault_cases(axis, lo, hi), f"bank_faults_{axis}_{lo:g}",
                           progress=progress)
        r_check, r_fault = observer.residual(check), observer.residual(faults)
        fa_bank = bank.decide(r_check, study.setpoints(check), check.time_min).flag.any(1)
        fa_single = _single(single, r_check, check).flag.any(1)
        dec = bank.decide(r_fault, study.setpoints(faults), faults.time_min)
        declared = dec.first_flag_min(after_min=study.ONSET_MIN)
        early = dec.flag[:, faults.time_min < study.ONSET_MIN].any(1)
        row = {"range": (lo, hi), "check_runs": len(check.cases),
               "false_alarms_bank": int(fa_bank.sum()),
               "false_alarms_single": int(fa_single.sum()),
               "max_wheel_speed": float(np.abs(check["axis/wheel.speed"]).max()),
               "faults": {}}
        for kind, value in FAULTS:
            idx = [b for b, c in enumerate(faults.cases) if study.fault_of(c) == (kind, value)]
            ok = [b for b in idx if not np.isnan(declared[b]) and not early[b]]
            delay = [declared[b] - study.ONSET_MIN for b in ok]
            row["faults"][f"{kind} {value:g}"] = (len(ok), len(idx),
                                                  float(np.median(delay)) if delay else None)
        rows.append(row)
    return rows


def _label(kind: str, axis: str, lo: float) -> str:
    """Cache labels; the 0-10-deg range's design and check runs are fdi/study.py's own."""
    return f"{kind}_{axis}" if lo == 0.0 else f"bank_{kind}_{axis}_{lo:g}"


def _single(th: Thresholds, residual, sw: Sweep) -> Decision:
    return th.decide(residual, study.setpoints(sw), sw.time_min)


def markdown(rows: list[dict]) -> str:
    names = list(rows[0]["faults"])
    lines = ["| range (deg) | false alarms, bank | false alarms, 0-10-deg thresholds only "
             "| max wheel speed (rad/s) | " + " | ".join(names) + " |",
             "|---|---|---|---|" + "---|" * len(names)]
    for r in rows:
        cells = [f"{n}/{m}" + (f", {d:.1f} min" if d is not None else "")
                 for n, m, d in r["faults"].values()]
        lines.append(f"| {r['range'][0]:g}-{r['range'][1]:g} | {r['false_alarms_bank']}/"
                     f"{r['check_runs']} | {r['false_alarms_single']}/{r['check_runs']} | "
                     f"{r['max_wheel_speed']:.1f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
