"""Tables 4.1-4.4 reproduced: one fault per run, each cell classified by phase.

``fault_table`` reads the in-loop decisions of every run of a fault sweep (fdi/studies/one_axis.py
fault_cases) and classifies them into the thesis's transient (100-120 min), intermediate
(120-160) and steady-state (> 160) phases (fdi/reports/phases.py). ``markdown`` lays the cells out
as the thesis does (rows: setpoint x phase, columns: fault value) with the thesis's own cell
under ours when the reference table is given; ``write_csv`` keeps every number.
"""

from __future__ import annotations

import csv
import os

import numpy as np

from acsflow.fdi.reports import phases
from acsflow.fdi.signals import Sweep
from acsflow.fdi.studies.one_axis import FAULT_VALUES, ONSET_MIN, decided, fault_of

UNIT = {"vbus": ("V_bus 8 V ->", "V", 8.0), "current": ("current 1 A ->", "A", 1.0)}


def fault_table(sw: Sweep, kind: str) -> list[dict]:
    """One row per (setpoint, fault value, phase): status, delay, interval, first flag."""
    dec = decided(sw)
    flags = dec.first_flag_min(after_min=ONSET_MIN)
    early = dec.flag[:, sw.time_min < ONSET_MIN].any(axis=1)
    rows = []
    for b, c in enumerate(sw.cases):
        _, value = fault_of(c)
        for cell in phases.classify(sw.time_min, dec.outside[b], ONSET_MIN):
            rows.append({"setpoint_deg": c["setpoint_deg"], "omega0": c["omega0"],
                         "to_value": value,
                         "phase": cell.phase, "status": cell.status,
                         "delay_min": cell.delay_min,
                         "ambiguous_from_min": cell.ambiguous_from_min,
                         "ambiguous_to_min": cell.ambiguous_to_min,
                         "detect_after_min": cell.detect_after_min,
                         "text": phases.cell_text(cell),
                         "declared_min": None if np.isnan(flags[b]) else float(flags[b]),
                         "flag_before_onset": bool(early[b])})
    return rows


def thesis_cells(kind: str, approach: str, path: str | None = None) -> dict:
    """{(setpoint, to_value, phase): raw cell text} of the thesis's table, {} if absent."""
    from acsflow.fdi.reports.compare import THESIS_DIR

    path = path or os.path.join(THESIS_DIR, "tables_4_1_to_4_4.csv")
    if not os.path.isfile(path):
        return {}
    with open(path, newline="") as fh:
        return {(float(r["setpoint_deg"]), float(r["to_value"]), r["phase"]): r["raw"]
                for r in csv.DictReader(fh)
                if r["fault_kind"] == kind and r["threshold_approach"] == approach}


def write_csv(rows: list[dict], path: str) -> None:
    from acsflow.runtime.results import atomic_write

    def write(fh):
        import io

        text = io.StringIO()
        w = csv.DictWriter(text, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
        fh.write(text.getvalue().encode())

    atomic_write(path, write)


def summary(rows: list[dict], kind: str) -> dict:
    """Per fault value: runs detected in steady state / declared, of all setpoints."""
    out = {}
    for v in FAULT_VALUES[kind]:
        ss = [r for r in rows if r["to_value"] == v and r["phase"] == "SS"]
        declared = [r["declared_min"] for r in ss if r["declared_min"] is not None]
        out[v] = {"steady_detected": sum(r["status"] != "UD" for r in ss), "runs": len(ss),
                  "declared": len(declared),
                  "median_declared_min": float(np.median(declared)) if declared else None,
                  "false_flags_before_onset": sum(r["flag_before_onset"] for r in ss)}
    return out


def markdown(rows: list[dict], kind: str, thesis: dict | None = None) -> str:
    """The table in the thesis's layout; with ``thesis``, its cell in italics below ours."""
    head, unit, _ = UNIT[kind]
    values = FAULT_VALUES[kind]
    lines = ["| setpoint | phase | " + " | ".join(f"{head} {v:g} {unit}" for v in values) + " |",
             "|---|---|" + "---|" * len(values)]
    by = {(r["setpoint_deg"], r["to_value"], r["phase"]): r for r in rows}
    for s in sorted({r["setpoint_deg"] for r in rows}):
        for ph, _, _ in phases.PHASES:
            cells = []
            for v in values:
                r = by.get((s, v, ph))
                text = r["text"] if r else "-"
                if thesis:
                    text += f"<br>*{thesis.get((s, v, ph), 'n/a')}*"
                cells.append(text)
            lines.append(f"| {s:g} deg | {ph} | " + " | ".join(cells) + " |")
    s = summary(rows, kind)
    lines += ["", "Steady state detected (of the setpoints), and declared by the 20-min rule: "
              + "; ".join(f"{v:g} {unit}: {d['steady_detected']}/{d['runs']}, declared "
                          f"{d['declared']}" for v, d in s.items())]
    return "\n".join(lines)


# ----- Table 4.5: noise robustness -----
def excursions(time_min: np.ndarray, outside: np.ndarray) -> list[tuple[float, float]]:
    """(start, end) minutes of every run of ``outside`` samples (end: first sample back
    inside, or the record end)."""
    o = np.concatenate([[False], np.asarray(outside, bool), [False]])
    edges = np.flatnonzero(o[1:] != o[:-1])
    t = np.append(time_min, time_min[-1])
    return [(float(t[a]), float(t[b])) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def robustness_rows(sw: Sweep) -> list[dict]:
    """Per (ripple increase, setpoint): band excursions, the longest, and the 20-min flag."""
    dec = decided(sw)
    rows = []
    for b, c in enumerate(sw.cases):
        exc = excursions(sw.time_min, dec.outside[b])
        rows.append({"noise_increase_pct": round(100.0 * (c.get("axis/wheel.ripple_scale", 1.0)
                                                          - 1.0)),
                     "setpoint_deg": c["setpoint_deg"], "excursions": len(exc),
                     "longest_min": max((e - s for s, e in exc), default=0.0),
                     "false_alarm": bool(dec.flag[b].any()),
                     "text": "; ".join(f"t = {s:.1f} to {e:.1f} min ({e - s:.1f} min)"
                                       for s, e in exc) or "None"})
    return rows


def robustness_markdown(rows: list[dict]) -> str:
    pcts = sorted({r["noise_increase_pct"] for r in rows})
    sps = sorted({r["setpoint_deg"] for r in rows})
    by = {(r["noise_increase_pct"], r["setpoint_deg"]): r for r in rows}
    lines = ["| ripple noise | " + " | ".join(f"{s:g} deg" for s in sps) + " | false alarm |",
             "|---|" + "---|" * (len(sps) + 1)]
    for p in pcts:
        cells = [by[p, s] for s in sps]
        text = [f"{c['excursions']} excursions, longest {c['longest_min']:.1f} min"
                if c["excursions"] else "None" for c in cells]
        alarm = "yes" if any(c["false_alarm"] for c in cells) else "no"
        lines.append(f"| +{p} % | " + " | ".join(text) + f" | {alarm} |")
    clean = [p for p in pcts if not any(by[p, s]["false_alarm"] for s in sps)]
    largest = max((p for p in clean if all(q in clean for q in pcts if q <= p)), default=None)
    lines += ["", "Largest ripple increase with zero false alarms (and none below it): "
              + (f"+{largest} %" if largest is not None else "none")]
    return "\n".join(lines)
