"""Three observers on the coupled three-axis ACS: isolation (4.1.3) and case studies (4.2).

One ATDNN observer per wheel (the thesis built yaw only; its future work asks for all
three), each with the threshold curves of its own axis (fdi/study.py design runs). A
run of an acs.yaml-based diagram (diagrams/isolation.yaml, patterns/F1.yaml, F2.yaml)
logs 3-vectors [roll, pitch, yaw]; every axis is observed and decided on its own, so a
flag names the faulty wheel (isolation). The magnitude class of a declared fault comes
from the filtered residual level at the declaration, relative to the band (our choice):
small < 10 x the band's half-width, medium < 100 x, large above.

Case studies (thesis 4.2): case 1 puts the pattern's faults on the yaw wheel only, case 2
on roll and pitch (yaw healthy), case 3 on all three wheels.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from acsflow.fdi import attitude, events, plant, study
from acsflow.fdi.decision import Decision, minutes_since_change, moving_average
from acsflow.fdi.sweep import ROOT, Sweep, simulate
from acsflow.fdi.thresholds import Thresholds

AXES = plant.AXES
ACS_SIGNALS = ("acs.angle", "acs.setpoint", "acs.command_avg", "acs.torque_avg",
               "acs.wheel_speed", "acs.wheel_current", "acs.v_bus", "acs.i_max",
               "acs.clipped_avg")
CASES = {1: ("yaw",), 2: ("roll", "pitch"), 3: AXES}
"""Thesis case -> faulty wheels."""
KINDS = {"vbus": 8.0, "current": 1.0}  # nominal values


@dataclass(frozen=True)
class AxisView:
    """One axis of a three-axis sweep, decided: filtered residual, band, flags (B, T)."""

    filtered: np.ndarray
    upper: np.ndarray
    lower: np.ndarray
    decision: Decision

    def declared(self, b: int) -> list[dict]:
        """Rising edges of the flag: declaration time, excursion start, magnitude class."""
        flag = self.decision.flag[b].astype(bool)
        t = self.decision.time_min
        out = []
        for k in np.flatnonzero(flag & ~np.concatenate([[False], flag[:-1]])):
            half = max(0.5 * (self.upper[b, k] - self.lower[b, k]), 1e-300)
            mid = 0.5 * (self.upper[b, k] + self.lower[b, k])
            level = abs(self.filtered[b, k] - mid) / half
            size = "small" if level < 10 else "medium" if level < 100 else "large"
            out.append({"time_min": float(t[k]), "onset_min": float(self.decision.onset_min[b, k]),
                        "magnitude": size})
        return out


def observe(sw: Sweep, observers: dict, thresholds: dict[str, Thresholds],
            prefix: str = "acs.") -> dict[str, AxisView]:
    """Residual, filter, band and decision of every observed axis of ``sw``; ``observers``
    maps an axis to a residual generator (``residual_of``: fdi/detectors.py)."""
    out = {}
    for i, axis in enumerate(AXES):
        if axis not in observers:
            continue
        get = {k: sw[prefix + k][..., i] for k in
               ("command_avg", "torque_avg", "wheel_speed", "setpoint", "clipped_avg")}
        r = observers[axis].residual_of(get["command_avg"], get["torque_avg"],
                                        get["wheel_speed"], sample_s=sw.sample_s,
                                        clipped=get["clipped_avg"])
        th = thresholds[axis]
        since = minutes_since_change(get["setpoint"], sw.sample_s)
        primary = r[0] if isinstance(r, tuple) else r  # a confirmed pair shows its primary
        out[axis] = AxisView(moving_average(primary, th.window),
                             np.interp(since, th.times_min, th.upper),
                             np.interp(since, th.times_min, th.lower),
                             th.decide(r, get["setpoint"], sw.time_min))
    return out


FDI_SIGNALS = ("fdi.residual", "fdi.filtered", "fdi.upper", "fdi.lower", "fdi.flag")
"""What the detectors inside a pattern diagram log (diagrams/fdi/acs.yaml outports)."""


def views_of_run(sw: Sweep, persist_min: float = 20.0, prefix: str = "fdi.") -> dict[str, AxisView]:
    """The decided axes of a run whose diagram holds the detectors (diagrams/fdi/acs.yaml):
    filtered residual, band and flag as the blocks computed them in the loop. A flag rises
    ``persist_min`` after its excursion began (PersistenceDecision), which gives onset_min."""
    t = sw.time_min
    out = {}
    for i, axis in enumerate(AXES):
        flag = sw[prefix + "flag"][..., i] > 0.5
        rise = flag & ~np.concatenate([np.zeros_like(flag[:, :1]), flag[:, :-1]], axis=1)
        back = int(round(persist_min * 60.0 / sw.sample_s))  # samples from onset to flag
        began = np.where(rise, t[np.maximum(np.arange(t.size) - back, 0)], -np.inf)
        onset = np.where(flag, np.maximum.accumulate(began, axis=1), -1.0)
        filtered = sw[prefix + "filtered"][..., i]
        upper, lower = sw[prefix + "upper"][..., i], sw[prefix + "lower"][..., i]
        outside = (filtered > upper) | (filtered < lower)
        out[axis] = AxisView(filtered, upper, lower, Decision(outside, flag, onset, t))
    return out


def observer_bank(models_dir: str, progress: bool = True, name: str = "atdnn"):
    """(observers, thresholds, design sweeps) per axis: detector ``name`` (the ATDNN of
    models_dir/AXIS.npz or a rival, fdi/detectors.py), each with the recall
    thresholds of its own axis's fault-free design runs (fdi/study.py).
    A missing or damaged model file raises ValueError (one line)."""
    from acsflow.fdi.detectors import detector

    observers, thresholds, designs = {}, {}, {}
    for axis in AXES:
        observers[axis] = detector(name, axis, models_dir)
        designs[axis] = study.run(study.design_cases(axis), f"design_{axis}", progress=progress)
        thresholds[axis] = study.design_thresholds(observers[axis], designs[axis])
    return observers, thresholds, designs


# ----- isolation (4.1.3) -----
ISOLATION = os.path.join(ROOT, "diagrams", "isolation.yaml")
ISOLATION_SETPOINTS = (3.0, 5.0, 7.0)


def isolation_faults() -> list[dict]:
    """The faults diagrams/isolation.yaml applies (its ``AXIS_KIND_faults`` parameters)."""
    from acsflow.runtime.yamlfile import load_yaml

    params = load_yaml(ISOLATION)["parameters"]
    return [{"axis": axis, "kind": kind, "value": float(row[2]), "onset_min": float(row[0]),
             "removal_min": float(row[1])}
            for axis in AXES for kind in KINDS for row in params.get(f"{axis}_{kind}_faults", [])]


def isolation(label: str = "isolation", progress: bool = True) -> Sweep:
    cases = [{"setpoint_deg": s} for s in ISOLATION_SETPOINTS]
    return simulate(ISOLATION, cases, signals=ACS_SIGNALS, label=label, progress=progress)


# ----- case studies (4.2) -----
def pattern_path(pattern: str) -> str:
    return os.path.join(ROOT, "diagrams", "patterns", f"{pattern}.yaml")


def pattern_faults(pattern: str) -> dict[str, list]:
    """The pattern's yaw fault rows by kind, read from its diagram file's parameters."""
    from acsflow.runtime.yamlfile import load_yaml

    params = load_yaml(pattern_path(pattern))["parameters"]
    return {k: [list(map(float, row)) for row in params[f"yaw_{k}_faults"]] for k in KINDS}


def case_overrides(pattern: str, case: int) -> dict:
    """Fault rows of ``case`` on every axis, padded with never-starting rows to one shape."""
    faults = pattern_faults(pattern)
    out = {}
    for axis in AXES:
        for kind, nominal in KINDS.items():
            rows = faults[kind] if axis in CASES[case] else []
            pad = len(faults[kind]) - len(rows)
            out[f"{axis}_{kind}_faults"] = rows + [[1e9, 1e9, nominal]] * pad
    return out


def case_study(pattern: str, cases=(1, 2, 3), progress: bool = True) -> Sweep:
    """The pattern's cases as one batch; the pattern diagram holds the ATDNN detectors of
    diagrams/fdi/acs.yaml, whose in-loop decisions :func:`views_of_run` reads."""
    return simulate(pattern_path(pattern), [case_overrides(pattern, c) for c in cases],
                    signals=ACS_SIGNALS + FDI_SIGNALS, label=f"case_{pattern}",
                    progress=progress)


def truth(pattern: str, case: int) -> list[dict]:
    """Every fault of the case: axis, kind, value, onset, removal (min), by onset."""
    out = [{"axis": axis, "kind": kind, "value": row[2], "onset_min": row[0],
            "removal_min": row[1]}
           for axis in CASES[case] for kind, rows in pattern_faults(pattern).items()
           for row in rows]
    return sorted(out, key=lambda f: (f["onset_min"], AXES.index(f["axis"])))


def drifts(sw: Sweep, b: int, limit_deg: float = 90.0, prefix: str = "acs.") -> list[tuple]:
    """(axis, start_min, end_min or None) of every stretch with an attitude error above
    ``limit_deg``; None: not recovered by the record end (fdi/attitude.py)."""
    err = np.abs(attitude.error_deg(sw[prefix + "angle"][b], sw[prefix + "setpoint"][b]))
    out = [(axis, s, e) for i, axis in enumerate(AXES)
           for s, e in attitude.stretches(sw.time_min, err[:, i] > limit_deg)]
    return sorted(out, key=lambda d: d[1])


def lost_min(sw: Sweep, b: int) -> float | None:
    """When the loop was lost for good (the first unrecovered drift), or None."""
    return min((s for _, s, e in drifts(sw, b) if e is None), default=None)


def fault_rows(view: AxisView, b: int, faults: list[dict], end_min: float) -> list[dict]:
    """Table 4.6 quantities of each fault on one axis (fdi/events.py); the recovery window
    ends at the next fault's onset on that axis or the record end."""
    t = view.decision.time_min
    out = []
    onsets = sorted(f["onset_min"] for f in faults)
    for f in sorted(faults, key=lambda f: f["onset_min"]):
        nxt = [o for o in onsets if o > f["onset_min"]]
        stop = min(nxt[0] if nxt else end_min, end_min)
        occ, rec = events.fault_events(t, view.filtered[b], view.upper[b], view.lower[b],
                                       f["onset_min"], min(f["removal_min"], stop), stop)
        out.append({**f, "occurrence": occ, "recovery": rec})
    return out
