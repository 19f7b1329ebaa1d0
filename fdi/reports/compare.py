"""Our Tables 4.1-4.5 next to the thesis's (../shared/reference/thesis_tables/*.csv).

Per fault value and phase: the setpoints (of 11) at which the fault is detected (D or
D_ambiguous) and the mean delay of the detected cells, ours | thesis's. The thesis's CSVs
keep its printed cells (NOTES.md lists the corrections made while reading them).
"""

from __future__ import annotations

import csv
import os

import numpy as np

from acsflow.fdi.reports import phases
from acsflow.fdi.studies.one_axis import FAULT_VALUES
from acsflow.runtime.manifest import REPO

THESIS_DIR = os.environ.get("ACSFLOW_THESIS_TABLES") or os.path.normpath(os.path.join(
    REPO, os.pardir, "shared",
    "reference", "thesis_tables"))
"""The thesis's tables as CSV: ``$ACSFLOW_THESIS_TABLES``, else ../shared/reference/
thesis_tables beside the project folder."""
TABLE = {("vbus", "recall"): "4.1", ("vbus", "training"): "4.2",
         ("current", "recall"): "4.3", ("current", "training"): "4.4"}


def read_thesis(name: str) -> list[dict]:
    """The rows of one of the thesis's CSV tables ([] when the folder lacks it)."""
    path = os.path.join(THESIS_DIR, name)
    if not os.path.isfile(path):
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _stats(cells: list[dict]) -> tuple[int, int, float | None]:
    """(detected, total, mean delay of the detected cells that state one)."""
    hit = [c for c in cells if c["status"] != "UD"]
    delays = [float(c["delay_min"]) for c in hit if c.get("delay_min") not in (None, "")]
    return len(hit), len(cells), (float(np.mean(delays)) if delays else None)


def _fmt(stat) -> str:
    if stat is None:
        return "n/a"
    n, total, delay = stat
    return f"{n}/{total}" + (f", {delay:.1f} min" if n and delay is not None else "")


def side_by_side(rows: list[dict], kind: str, approach: str) -> str:
    """Markdown: one line per fault value, ours | thesis per phase."""
    thesis = [r for r in read_thesis("tables_4_1_to_4_4.csv")
              if r["fault_kind"] == kind and r["threshold_approach"] == approach]
    head = " | ".join(f"{p} ours | {p} thesis" for p, _, _ in phases.PHASES)
    lines = [f"| to | {head} |", "|---|" + "---|" * (2 * len(phases.PHASES))]
    unit = "V" if kind == "vbus" else "A"
    for v in FAULT_VALUES[kind]:
        cells = []
        for p, _, _ in phases.PHASES:
            ours = [r for r in rows if r["to_value"] == v and r["phase"] == p]
            theirs = [r for r in thesis if float(r["to_value"]) == v and r["phase"] == p]
            cells += [_fmt(_stats(ours)) if ours else "n/a",
                      _fmt(_stats(theirs)) if theirs else "not in the table"]
        lines.append(f"| {v:g} {unit} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def robustness_side_by_side(rows: list[dict]) -> str:
    """Per ripple increase: excursions and false alarms, ours | thesis's Table 4.5."""
    thesis = read_thesis("table_4_5.csv")
    pcts = sorted({r["noise_increase_pct"] for r in rows})
    lines = ["| ripple noise | excursions ours | false alarm ours | excursions thesis "
             "| false alarm thesis |", "|---|---|---|---|---|"]
    for p in pcts:
        ours = [r for r in rows if r["noise_increase_pct"] == p]
        theirs = [r for r in thesis if int(float(r["noise_increase_pct"])) == p
                  and r["excursion"] not in ("", "0")]
        fa_t = any(r["false_alarm"] == "yes" for r in theirs)
        lines.append(f"| +{p} % | {sum(r['excursions'] for r in ours)} | "
                     f"{'yes' if any(r['false_alarm'] for r in ours) else 'no'} | "
                     f"{len(theirs) if thesis else 'n/a'} | "
                     f"{('yes' if fa_t else 'no') if thesis else 'n/a'} |")
    return "\n".join(lines)
