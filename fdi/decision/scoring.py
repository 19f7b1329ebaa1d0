"""Declared faults against the true ones: matching, per-fault rows, false alarms, CSV.

A declaration is ``{"axis", "time_min", "onset_min", "magnitude"}`` (views.AxisView
.declared), a true fault ``{"axis", "kind", "value", "onset_min", "removal_min"}``
(threeaxis.truth, isolation_faults). Campaign-wide rates (detection, delay, false alarms
per 1000 h, isolation accuracy) are campaign.score.
"""

from __future__ import annotations

import csv
from dataclasses import asdict, dataclass, fields

import numpy as np


def declarations(views, b: int) -> list[dict]:
    """Every axis's declarations in scenario ``b``, by time."""
    out = [{"axis": axis, **d} for axis, v in views.items() for d in v.declared(b)]
    return sorted(out, key=lambda d: d["time_min"])


def match(declared: list[dict], faults: list[dict], grace_min: float = 60.0):
    """Pair each fault with the first declaration on its axis within [onset, removal +
    grace]. Later declarations in that window (the residual re-entering the band, e.g. at a
    setpoint change, and leaving it again) repeat the same fault; the declarations in no
    fault's window are false alarms (axis, declaration)."""
    def window(f, d):
        return d["axis"] == f["axis"] and \
            f["onset_min"] <= d["time_min"] <= f["removal_min"] + grace_min

    pairs = [(f, next((d for d in declared if window(f, d)), None)) for f in faults]
    extra = [d for d in declared if not any(window(f, d) for f in faults)]
    return pairs, extra


def already_flagged(views, b: int, fault: dict) -> float | None:
    """When the flag that is up on the fault's axis at its onset was raised (None: the
    flag is down): an earlier, still-flagged fault on the same wheel covers this one."""
    d = views[fault["axis"]]
    k = int(np.searchsorted(d.time_min, fault["onset_min"]))
    if k >= d.time_min.size or not d.flag[b, k]:
        return None
    j = k
    while j > 0 and d.flag[b, j - 1]:
        j -= 1
    return float(d.time_min[j])


@dataclass(frozen=True)
class FaultRow:
    """One true fault and its declaration (NaN: none; ``covered_since_min``: the flag of
    an earlier fault on that wheel was still up at the onset, NaN otherwise)."""

    scenario: int
    axis: str
    kind: str
    value: float
    onset_min: float
    removal_min: float
    declared_min: float
    delay_min: float
    excursion_min: float
    magnitude: str
    covered_since_min: float


@dataclass(frozen=True)
class FalseAlarm:
    scenario: int
    axis: str
    declared_min: float


def rows(views, b: int, faults: list[dict], grace_min: float = 60.0):
    """(FaultRow per fault, FalseAlarm per unmatched declaration) of scenario ``b``."""
    pairs, extra = match(declarations(views, b), faults, grace_min)
    out = []
    for f, d in pairs:
        up = already_flagged(views, b, f) if d is None else None
        out.append(FaultRow(b, f["axis"], f["kind"], float(f["value"]), float(f["onset_min"]),
                            float(f["removal_min"]),
                            np.nan if d is None else d["time_min"],
                            np.nan if d is None else d["time_min"] - f["onset_min"],
                            np.nan if d is None else d["onset_min"],
                            "" if d is None else d["magnitude"],
                            np.nan if up is None else up))
    return out, [FalseAlarm(b, d["axis"], d["time_min"]) for d in extra]


def write_csv(items: list, path: str) -> None:
    """FaultRow or FalseAlarm dataclasses as a CSV with a header (times in min)."""
    if not items:
        open(path, "w").close()
        return
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, [f.name for f in fields(items[0])])
        w.writeheader()
        for it in items:
            w.writerow({k: (f"{v:.1f}" if isinstance(v, float) else v)
                        for k, v in asdict(it).items()})
