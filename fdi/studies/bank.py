"""A bank of detectors over the attitude range 0-30 deg (thesis section 1.4, its future work).

The thesis proposes one observer per setpoint range, selected by the commanded attitude.
Here every range (0-10, 10-20, 20-30 deg) gets its own threshold curves, built like
fdi/studies/one_axis.py's from fault-free steps to setpoints inside that range; the network is
shared, because its input (the trim-referenced command, fdi/observers/inputs.py) does not depend on
the attitude, only the size of the step's transient does: a 25-deg slew keeps the command
on its +-5 V rail for minutes and drives the wheel to 40 rad/s, a transient that the
thresholds of 2.5-7.5-deg steps flag as a fault 20.5 min after the step (measured). The
band of the range holding the |setpoint| applies: every run here steps into one range and
stays there, so each runs diagrams/fdi/axis.yaml with its range's curves in the loop.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from acsflow.fdi.observers.detectors import Detector
from acsflow.fdi.studies import one_axis

RANGES = ((0.0, 10.0), (10.0, 20.0), (20.0, 30.0))
"""Setpoint ranges (deg) of the bank."""


def setpoints(lo: float, hi: float) -> tuple[float, ...]:
    """The design/check setpoints of a range: 2.5 deg inside its ends, in 0.5-deg steps."""
    return tuple(float(s) for s in np.arange(lo + 2.5, hi - 2.5 + 1e-9, 0.5))


def design_cases(axis: str, lo: float, hi: float) -> list:
    return one_axis.design_cases(axis, replace(one_axis.THESIS, setpoints=setpoints(lo, hi)))


def check_cases(axis: str, lo: float, hi: float) -> list:
    rng = np.random.default_rng(int(2026 + lo))
    return [one_axis.case(axis, s, round(float(rng.uniform(20.0, 30.0)), 3), seed)
            for seed in one_axis.THESIS.check_seeds for s in setpoints(lo, hi)]


FAULTS = (("vbus", 3.0), ("vbus", 4.0), ("vbus", 5.0), ("current", 0.3), ("current", 0.5))


def fault_cases(axis: str, lo: float, hi: float) -> list:
    return [one_axis.case(axis, s, 25.0, one_axis.FAULT_SEED, f) for s in setpoints(lo, hi)
            for f in FAULTS]


def curves(axis: str, detector: Detector, lo: float, hi: float, progress: bool = True):
    """The threshold-curve file of the range [lo, hi] deg (its design runs, cached)."""
    th = one_axis.design_thresholds(detector, axis, cases=design_cases(axis, lo, hi),
                                 label=_label("design", axis, lo), progress=progress)
    return one_axis.curves_file(th, f"bank_{axis}_{detector.name.replace('&', '+')}_{lo:g}")


def evaluate(axis: str, detector: Detector, progress: bool = True) -> list[dict]:
    """Per range: false alarms on unseen fault-free runs with the bank and with the
    2.5-7.5-deg thresholds alone, and the faults declared (of the range's setpoints)."""
    files = [curves(axis, detector, lo, hi, progress) for lo, hi in RANGES]
    rows = []
    for (lo, hi), own in zip(RANGES, files, strict=True):
        def run(cases, label, path):
            return one_axis.run(cases, label, detector, axis, path, progress=progress)

        check = run(check_cases(axis, lo, hi), _label("check", axis, lo), own)
        single = check if lo == 0.0 else run(check_cases(axis, lo, hi),
                                             _label("check", axis, lo) + "_single", files[0])
        faults = run(fault_cases(axis, lo, hi), f"bank_faults_{axis}_{lo:g}", own)
        dec = one_axis.decided(faults)
        declared = dec.first_flag_min(after_min=one_axis.ONSET_MIN)
        early = dec.flag[:, faults.time_min < one_axis.ONSET_MIN].any(1)
        row = {"range": (lo, hi), "check_runs": len(check.cases),
               "false_alarms_bank": int(one_axis.false_alarms(check).sum()),
               "false_alarms_single": int(one_axis.false_alarms(single).sum()),
               "max_wheel_speed": float(np.abs(check["axis.wheel_speed"]).max()),
               "faults": {}}
        for kind, value in FAULTS:
            idx = [b for b, c in enumerate(faults.cases) if one_axis.fault_of(c) == (kind, value)]
            ok = [b for b in idx if not np.isnan(declared[b]) and not early[b]]
            delay = [declared[b] - one_axis.ONSET_MIN for b in ok]
            row["faults"][f"{kind} {value:g}"] = (len(ok), len(idx),
                                                  float(np.median(delay)) if delay else None)
        rows.append(row)
    return rows


def _label(kind: str, axis: str, lo: float) -> str:
    """Cache labels; the 0-10-deg range's design and check runs are fdi/studies/one_axis.py's
    own."""
    return f"{kind}_{axis}_recall" if lo == 0.0 else f"bank_{kind}_{axis}_{lo:g}"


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
