"""One detector x rule of a campaign scored: per-fault rows, the summary, its table and CSV.

Inputs per scenario: the true faults (``case.faults``: fdi/vocabulary.py Faults, times in
min), the Declarations (class or None, torque deficit) and what each fault did
(``fates``: ``acts_min`` the first sample it acts on the wheel, NaN never;
``acts`` it acted for at least a minute; ``compensable``). Detection, delays, false alarms
per 1000 axis-hours, isolation and severity agreement are campaign.score's rules: a fault
is detected by the first declaration on its axis within [onset, removal + grace].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from acsflow.fdi.scenarios import campaign
from acsflow.fdi.vocabulary import KINDS, match

CLASSES = tuple((k, m) for k in KINDS for m in ("large", "medium", "small"))


@dataclass(frozen=True)
class ChainFaultRow:
    """One true fault and the chain's first declaration on it (NaN / '' when none);
    ``delay_min`` from the onset, ``acting_delay_min`` from the first acting sample."""

    chain: str
    scenario: int
    axis: str
    kind: str
    value: float
    magnitude: str
    onset_min: float
    removal_min: float
    acts_min: float
    acts: bool
    compensable: bool
    declared_min: float
    delay_min: float
    acting_delay_min: float
    severity: str
    deficit_nm: float


def fault_rows(chain: str, cases, declared, fates,
               grace_min: float = 60.0) -> list[ChainFaultRow]:
    """A ChainFaultRow per fault of every case."""
    out = []
    for s, (case, decs, fs) in enumerate(zip(cases, declared, fates, strict=True)):
        pairs, _ = match(decs, case.faults, grace_min)
        for m, fate in zip(pairs, fs, strict=True):
            f, hit = m.fault, m.declaration
            t = np.nan if hit is None else float(hit.time_min)
            out.append(ChainFaultRow(chain, s, f.axis, f.kind, f.value, f.magnitude,
                                     f.onset_min, f.until_min(), fate.acts_min, fate.acts,
                                     fate.compensable, t, t - f.onset_min,
                                     t - fate.acts_min if fate.acts else np.nan,
                                     "" if hit is None else (hit.magnitude or ""),
                                     np.nan if hit is None else float(hit.deficit_nm)))
    return out


def _pct(x: list, q: float) -> float:
    return float(np.percentile(x, q)) if len(x) else np.nan


@dataclass(frozen=True)
class Summary:
    """A chain's campaign: ``by_class[(kind, magnitude)] = (faults, acting, detected,
    detected among the acting)``; delays (min, from the first acting sample, detected
    acting faults) median and 90th percentile, overall and per class; campaign.CampaignScore's
    false alarms, fault-free hours, isolation errors and severity agreement."""

    chain: str
    by_class: dict
    delays: dict
    median_delay_min: float
    p90_delay_min: float
    score: campaign.CampaignScore

    @property
    def detected_acting(self) -> tuple[int, int]:
        return (sum(v[3] for v in self.by_class.values()),
                sum(v[1] for v in self.by_class.values()))


def summarise(chain: str, cases, declared, rows: list[ChainFaultRow],
              grace_min: float = 60.0) -> Summary:
    """Summary of ``chain`` from its rows and declarations (false alarms: campaign.score)."""
    sc = campaign.score(cases, declared, grace_min)
    by_class, delays = {}, {}
    for key in CLASSES:
        mine = [r for r in rows if (r.kind, r.magnitude) == key]
        acting = [r for r in mine if r.acts]
        hit = [r for r in acting if np.isfinite(r.declared_min)]
        by_class[key] = (len(mine), len(acting), sum(np.isfinite(r.declared_min) for r in mine),
                         len(hit))
        delays[key] = [r.acting_delay_min for r in hit]
    every = [d for v in delays.values() for d in v]
    return Summary(chain, by_class, delays, _pct(every, 50), _pct(every, 90), sc)


def _cell(s: Summary, key) -> str:
    n, acting, _, hit = s.by_class[key]
    if not acting:
        return f"- ({n})"
    d = s.delays[key]
    return f"{hit}/{acting}" + (f": {_pct(d, 50):.1f} / {_pct(d, 90):.1f}" if d else "")


def markdown(summaries: list[Summary]) -> str:
    """Two tables: the overall scores per chain, and detection + delays per class."""
    lines = ["| detector x rule | detected / acting faults | all faults detected | median / "
             "90% delay (min) | false alarms / 1000 axis-h | isolation errors | severity "
             "agreement |", "|---|---|---|---|---|---|---|"]
    for s in summaries:
        hit, acting = s.detected_acting
        sc = s.score
        lines.append(f"| {s.chain} | {hit}/{acting} | {sc.detection_rate:.2f} "
                     f"({sc.n_faults}) | {s.median_delay_min:.1f} / {s.p90_delay_min:.1f} | "
                     f"{sc.false_alarms_per_1000h:.2f} ({sc.false_alarms} in "
                     f"{sc.fault_free_hours:.0f} h) | {sc.isolation_errors} | "
                     f"{sc.magnitude_accuracy:.2f} |")
    lines += ["", "Per fault class (8 V -> x: large < 2, medium 2-4, small 4-5 V; 1 A -> x: "
              "large < 0.2, medium 0.2-0.4, small 0.4-0.6 A): detected / faults that acted "
              "for >= 1 min: median / 90% delay after the first acting sample, min "
              "(\"- (n)\": none of n acted).", "",
              "| detector x rule | " + " | ".join(f"{k} {m}" for k, m in CLASSES) + " |",
              "|---|" + "---|" * len(CLASSES)]
    for s in summaries:
        lines.append(f"| {s.chain} | " + " | ".join(_cell(s, k) for k in CLASSES) + " |")
    return "\n".join(lines) + "\n"


def confusion(rows: list[ChainFaultRow]) -> dict:
    """{(true class, declared class): count} over the detected faults."""
    out: dict = {}
    for r in rows:
        if r.severity:
            out[(r.magnitude, r.severity)] = out.get((r.magnitude, r.severity), 0) + 1
    return out


def agreement(rows: list[ChainFaultRow], medium_at: float, large_at: float) -> float:
    """Fraction of detected faults (with a deficit) whose true class is the class of their
    deficit at the declaration under the boundaries ``medium_at`` < ``large_at`` [N·m]
    (blocks.detection.severity_class, the blocks' rule)."""
    from acsflow.blocks.detection import severity_class

    names = {1.0: "small", 2.0: "medium", 3.0: "large"}
    hit = [r for r in rows if np.isfinite(r.deficit_nm)]
    if not hit:
        return np.nan
    got = severity_class(np.array([r.deficit_nm for r in hit]), medium_at, large_at)
    return float(np.mean([names[float(g)] == r.magnitude for g, r in zip(got, hit, strict=True)]))


GRID_NM = tuple(float(x) for x in np.geomspace(1e-4, 3e-2, 41))
"""Candidate severity boundaries, N·m (10 per decade)."""


def calibrate(rows: list[ChainFaultRow], grid=GRID_NM):
    """(medium_at, large_at, agreement) maximising :func:`agreement` over pairs of ``grid``
    [N·m] (ties: the first, smallest boundaries)."""
    best = (np.nan, np.nan, -1.0)
    for i, m in enumerate(grid):
        for big in grid[i + 1:]:
            a = agreement(rows, float(m), float(big))
            if a > best[2]:
                best = (float(m), float(big), a)
    return best


def write_csv(items: list, path: str) -> None:
    """Dataclass rows (ChainFaultRow, declarations) as CSV, floats to 6 significant digits
    (deficits are ~1e-3 N·m: scoring.write_csv's 0.1 would erase them)."""
    import csv
    from dataclasses import asdict, fields

    with open(path, "w", newline="") as fh:
        if not items:
            return
        w = csv.DictWriter(fh, [f.name for f in fields(items[0])])
        w.writeheader()
        for it in items:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v)
                        for k, v in asdict(it).items()})
