"""Declared faults against the true ones, per scenario of a run: per-fault rows, false alarms, CSV.

The declarations are the rising edges of every axis's flag (views.AxisView.declared), the
true faults a scenario's (fdi/vocabulary.py Fault: threeaxis.truth, isolation_faults,
scenario files); they are paired by fdi/vocabulary.py's ``match``. Campaign-wide rates
(detection, delay, false alarms per 1000 h, isolation accuracy) are campaign.score.
"""

from __future__ import annotations

import csv
from dataclasses import asdict, dataclass, fields

import numpy as np

from acsflow.fdi.vocabulary import Declaration, Fault, match


def declarations(views, b: int) -> list[Declaration]:
    """Every axis's declarations in scenario ``b``, by time."""
    out = [d for axis, v in views.items() for d in v.declared(b, axis)]
    return sorted(out, key=lambda d: d.time_min)


def already_flagged(views, b: int, fault: Fault) -> float | None:
    """When the flag that is up on the fault's axis at its onset was raised (None: the
    flag is down): an earlier, still-flagged fault on the same wheel covers this one."""
    d = views[fault.axis]
    k = int(np.searchsorted(d.time_min, fault.onset_min))
    if k >= d.time_min.size or not d.flag[b, k]:
        return None
    j = k
    while j > 0 and d.flag[b, j - 1]:
        j -= 1
    return float(d.time_min[j])


@dataclass(frozen=True)
class FaultRow:
    """One true fault and its declaration (NaN: none; ``removal_min`` None: never removed;
    ``covered_since_min``: the flag of an earlier fault on that wheel was still up at the
    onset, NaN otherwise)."""

    scenario: int
    axis: str
    kind: str
    value: float
    onset_min: float
    removal_min: float | None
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


def rows(views, b: int, faults, grace_min: float = 60.0):
    """(FaultRow per fault, FalseAlarm per unmatched declaration) of scenario ``b``."""
    pairs, extra = match(declarations(views, b), faults, grace_min)
    out = []
    for m in pairs:
        f, d = m.fault, m.declaration
        up = already_flagged(views, b, f) if d is None else None
        out.append(FaultRow(b, f.axis, f.kind, float(f.value), float(f.onset_min),
                            f.removal_min, np.nan if d is None else d.time_min, m.delay_min,
                            np.nan if d is None else d.onset_min,
                            "" if d is None else d.magnitude,
                            np.nan if up is None else up))
    return out, [FalseAlarm(b, d.axis, d.time_min) for d in extra]


def write_csv(items: list, path: str) -> None:
    """FaultRow or FalseAlarm dataclasses as a CSV with a header (times in min; a fault
    never removed: an empty removal_min)."""
    if not items:
        open(path, "w").close()
        return
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, [f.name for f in fields(items[0])])
        w.writeheader()
        for it in items:
            w.writerow({k: (f"{v:.1f}" if isinstance(v, float) else "" if v is None else v)
                        for k, v in asdict(it).items()})
