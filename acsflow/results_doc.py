"""docs/results.md: our reproduction of the thesis's chapter 4, side by side with its tables.

    python -m acsflow.results_doc [--out docs/results.md]     (make results)

Runs (or reads from the out/data cache) every study with the committed observers
(models/*.npz) and writes docs/results.md plus the full tables and figures under
docs/results/. Only simulated numbers go into the Markdown (no timings, no dates), so a
clean clone regenerates the committed file exactly.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

from acsflow.fdi import plant
from acsflow.fdi.decision import views
from acsflow.fdi.decision.scoring import already_flagged, declarations
from acsflow.fdi.observers.detectors import STEADY_LEVELS_V, Detector, steady_gain
from acsflow.fdi.observers.model import load_model
from acsflow.fdi.plant import AXES
from acsflow.fdi.reports import compare, tables
from acsflow.fdi.studies import one_axis, three_axis
from acsflow.fdi.vocabulary import match
from acsflow.runtime.manifest import REPO

AXIS = "yaw"  # the thesis's observed axis for Tables 4.1-4.6


def _curves(det: Detector, ths: dict) -> dict:
    """Each axis's threshold file (written to the cache) for the in-loop runs."""
    return {a: one_axis.curves_file(th, f"{a}_{det.name.replace('&', '+')}")
            for a, th in ths.items()}


def false_alarm_section(det, ths) -> list[str]:
    lines = ["## Zero false alarms: fault-free runs never seen by the thresholds", "",
             f"Thresholds per axis from {len(one_axis.design_cases('yaw'))} fault-free runs "
             "(setpoints 2.5-7.5 deg in 0.5 deg steps x initial wheel speeds 20, 25, 30 rad/s "
             f"x seeds {one_axis.THESIS.design_seeds}); checked on "
             f"{len(one_axis.check_cases('yaw'))} "
             "others (every setpoint x seeds "
             f"{one_axis.THESIS.check_seeds[0]}-{one_axis.THESIS.check_seeds[-1]}, "
             "each with an initial wheel speed drawn from 20-30 rad/s).", "",
             "| axis | observer input | window | alpha up / low | std floor (N m) "
             "| false alarms |", "|---|---|---|---|---|---|"]
    files = _curves(det, ths)
    for axis in AXES:
        check = one_axis.run(one_axis.check_cases(axis), f"check_{axis}_recall", det, axis,
                          files[axis])
        fa = one_axis.false_alarms(check)
        th = ths[axis]
        lines.append(f"| {axis} | {load_model(det.model_of(axis)).exo_input} | {th.window} | "
                     f"{th.alpha_upper:+.2f} / {th.alpha_lower:+.2f} | {th.std_floor:.3g} | "
                     f"{int(fa.sum())} / {fa.size} |")
    return lines + [""]


def tables_section(det, ths, folder: str) -> list[str]:
    lines = ["## Tables 4.1-4.4: one fault at t = 100 min, yaw", "",
             "Cells: setpoints (of 11) with the fault detected in the phase (D or D but "
             "ambiguous), and the mean delay from the phase start of those that state one "
             "(T.P. 100-120 min, I.P. 120-160, S.S. > 160). Ours | thesis. Full tables, "
             "cell by cell with the thesis's cell under ours: docs/results/table_*.md.", ""]
    for kind in ("vbus", "current"):
        for approach in ("recall", "training"):
            th = ths[AXIS] if approach == "recall" else one_axis.design_thresholds(
                det, AXIS, approach)
            sw = one_axis.run(one_axis.fault_cases(AXIS, kind), f"faults_{AXIS}_{kind}_{approach}",
                           det, AXIS, one_axis.curves_file(th, f"{AXIS}_{det.name}_{approach}"))
            rows = tables.fault_table(sw, kind)
            name = f"table_{compare.TABLE[kind, approach].replace('.', '_')}"
            full = tables.markdown(rows, kind, tables.thesis_cells(kind, approach))
            _write(os.path.join(folder, name + ".md"),
                   f"# Table {compare.TABLE[kind, approach]} ({kind}, {approach} thresholds: "
                   f"window {th.window}, alpha {th.alpha_upper:+.2f} / {th.alpha_lower:+.2f})"
                   "\n\nOurs, with the thesis's cell in italics below.\n\n" + full + "\n")
            lines += [f"### Table {compare.TABLE[kind, approach]}: {kind}, {approach} "
                      f"thresholds (window {th.window}, alpha {th.alpha_upper:+.2f} / "
                      f"{th.alpha_lower:+.2f})", "", compare.side_by_side(rows, kind, approach),
                      ""]
    return lines


def knife_edge_section(det, ths) -> list[str]:
    """1 -> 0.4 A as a function of the wheel speed (reaction_wheel.md 1.7)."""
    sw = one_axis.run(one_axis.knife_edge_cases(AXIS), f"knife_{AXIS}", det, AXIS,
                   _curves(det, ths)[AXIS])
    rows = tables.fault_table(sw, "current")
    lines = ["### Current 1 -> 0.4 A against the initial wheel speed (yaw)", "",
             "The limit binds only where the friction needs more than 0.4 A, above "
             "(0.4 k_t - tau_c)/tau_v = 25.0 rad/s (reaction_wheel.md 1.7); the thesis "
             "does not state the speed of its runs.", "",
             "| initial speed (rad/s) | current the friction needs (A) | S.S. detected "
             "| declared |", "|---|---|---|---|"]
    for w in one_axis.KNIFE_SPEEDS:
        ss = [r for r in rows if r["omega0"] == w and r["phase"] == "SS"]
        need = float(plant.friction_current_a(w))
        lines.append(f"| {w:g} | {need:.3f} | {sum(r['status'] != 'UD' for r in ss)}/"
                     f"{len(ss)} | {sum(r['declared_min'] is not None for r in ss)}/{len(ss)} |")
    return lines + [""]


def robustness_section(det, ths) -> list[str]:
    sw = one_axis.run(one_axis.noise_cases(AXIS), f"noise_{AXIS}", det, AXIS,
                      _curves(det, ths)[AXIS])
    rows = tables.robustness_rows(sw)
    text = tables.robustness_markdown(rows)
    return ["## Table 4.5: ripple noise raised 10-100 %, fault-free, yaw at 3, 4, 5 deg", "",
            compare.robustness_side_by_side(rows), "", text.splitlines()[-1]
            + " (thesis: up to +70 %).", ""]


def isolation_section(det) -> list[str]:
    sw = three_axis.isolation(det)
    decided = views.views(sw)
    lines = ["## Isolation (4.1.3): roll V_bus 8 -> 3 V from 80 min, pitch 1 -> 0.3 A from "
             "120 min, yaw healthy (coupled three-axis diagram)", "",
             "| setpoint | roll declared (min) | pitch declared (min) | yaw flags |",
             "|---|---|---|---|"]
    for b, c in enumerate(sw.cases):
        d = declarations(decided, b)
        first = {a: next((x.time_min for x in d if x.axis == a), None) for a in AXES}
        yaw = sum(1 for x in d if x.axis == "yaw")
        lines.append(f"| {c['setpoint_deg']:g} deg | {_t(first['roll'])} | "
                     f"{_t(first['pitch'])} | {yaw} |")
    return lines + [""]


def case_section(det) -> list[str]:
    thesis = compare.read_thesis("table_4_6.csv")
    lines = ["## Case studies (4.2, Table 4.6): F1 and F2 over 3000 min, three observers", "",
             "Case 1: faults on yaw; case 2: on roll and pitch (yaw healthy); case 3: on all "
             "three. 'first crossing' is the delay from the onset to the first threshold "
             "crossing (the thesis's 'Detected with N delay'), 'declared' the 20-min-"
             "confirmed flag. The thesis observed yaw only.", ""]
    for pattern in ("F1", "F2"):
        sw = three_axis.case_study(pattern, detector=det)
        decided = views.views(sw)
        summary = []
        for case in (1, 2, 3):
            b = case - 1
            lost = three_axis.lost_min(sw, b)
            end = np.inf if lost is None else lost
            pairs, extra = match(declarations(decided, b), three_axis.truth(pattern, case))
            pairs = [m for m in pairs if m.fault.onset_min < end]
            extra = [d for d in extra if d.time_min < end]
            hit = sum(m.declaration is not None for m in pairs)
            covered = sum(m.declaration is None and already_flagged(decided, b, m.fault)
                          is not None for m in pairs)
            summary.append(f"case {case}: {hit} of {len(pairs)} faults declared"
                           + (f" (+{covered} while the flag of an earlier fault was up)"
                              if covered else "")
                           + f", {len(extra)} false alarms"
                           + "".join(f" ({d.axis} {d.time_min:.0f} min)" for d in extra)
                           + ("" if lost is None else
                              f"; attitude control lost for good at {lost:.0f} min (counted "
                              "up to there)"))
        lines += [f"### {pattern}", "", "; ".join(summary) + ".", "",
                  "| yaw fault | onset | case 1: first crossing / declared (min after onset) "
                  "| thesis case 1 | case 3: ours | thesis case 3 |", "|---|---|---|---|---|---|"]
        for f in three_axis.truth(pattern, 1):
            cells = []
            for case in (1, 3):
                rows = three_axis.fault_rows(decided["yaw"], case - 1,
                                            [g for g in three_axis.truth(pattern, case)
                                             if g.axis == "yaw"], sw.time_min[-1])
                occ = next(r["occurrence"] for r in rows if r["fault"].onset_min == f.onset_min
                           and r["fault"].kind == f.kind)
                cells.append(f"{_t(occ.detection_delay_min)} / {_t(occ.declaration_delay_min)}")
                th = [r for r in thesis if r["pattern"] == pattern and r["case"] == str(case)
                      and r["event"] == "occurrence" and r["fault_kind"] == f.kind
                      and float(r["fault_onset_min"]) == f.onset_min]
                cells.append(("detected" if th[0]["fault_detected"] == "yes" else "undetected")
                             + (f", {th[0]['detection_delay_min']} min"
                                if th[0]["detection_delay_min"] else "") if th else "n/a")
            lines.append(f"| {f.applied} | {f.onset_min:g} | " + " | ".join(cells) + " |")
        lines += [""]
    return lines


def healthy_axis_section(models_dir: str) -> list[str]:
    """Flags on the healthy yaw wheel (isolation study, case 2 of F1/F2) by detector."""
    names = _detectors()
    atdnn = Detector.named("atdnn", models_dir)
    lost = {p: three_axis.lost_min(three_axis.case_study(p, detector=atdnn), 1)
            for p in ("F1", "F2")}
    lost_note = {p: "" if v is None else f"; loop lost at {v:.0f}" for p, v in lost.items()}
    lines = ["## Isolation by detector: the healthy yaw wheel", "",
             "Declarations on the healthy yaw wheel, every detector with its own thresholds "
             "(`acsflow fdi isolation|case --detector NAME`). In case 2 both other wheels "
             "lose current (1 -> 0.3 A) from 1300 to 1400 min: each sheds ~0.058 N m s into "
             "the body, which turns by up to 12 deg before the momentum dump's rate term "
             "stops it (docs/plant.md). With every wheel spinning at ~25 rad/s that rotation "
             "moves momentum into the yaw axis: the healthy yaw wheel speeds up from 25.0 to "
             "28.9 rad/s within 3 min and back after the removal, a healthy wheel following "
             "its command. The steady-state gain is the observer's estimate under a sustained "
             "command above the trim over the healthy wheel's torque (k_t G_d per volt): its "
             "residual under a sustained load is (1 - gain) times the load.", "",
             "| detector | isolation study, yaw flags at 3/5/7 deg | F1 case 2: yaw declared "
             f"at (min{lost_note['F1']}) | F2 case 2: yaw declared at (min{lost_note['F2']}) "
             "| steady-state gain (yaw) at "
             + ", ".join(f"{1e3 * v:+g}" for v in STEADY_LEVELS_V) + " mV |",
             "|---|---|---|---|---|"]
    for name in names:
        det = Detector.named(name, models_dir)
        iso = three_axis.isolation(det)
        decided = views.views(iso)
        cells = ["/".join(str(sum(d.axis == "yaw" for d in declarations(decided, b)))
                          for b in range(len(iso.cases)))]
        for p in ("F1", "F2"):
            decided = views.views(three_axis.case_study(p, detector=det))
            t = [f"{d.time_min:.1f}" for d in declarations(decided, 1) if d.axis == "yaw"]
            cells.append(", ".join(t) or "none")
        cells.append(" ".join(f"{g:.2f}" for g in steady_gain(load_model(det.model_of("yaw"))))
                     if name == "atdnn" else "n/a (not an ATDNN)")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines + [""]


def bank_section(det) -> list[str]:
    from acsflow.fdi.studies import bank

    rows = bank.evaluate(AXIS, det, progress=True)
    return ["## Beyond the thesis: a bank of detectors over 0-30 deg (yaw)", "",
            "`acsflow fdi bank`: threshold curves per setpoint range, built from fault-free "
            "steps to setpoints inside it (fdi/studies/bank.py; the network is shared: its input "
            "does not depend on the attitude), the range chosen by the current setpoint. "
            "False alarms on unseen fault-free runs (10 seeds x the range's setpoints, "
            "wheel speeds drawn in 20-30 rad/s), with the bank and with the 0-10-deg "
            "thresholds alone; faults at t = 100 min at 25 rad/s: declared / runs, median "
            "delay.", "", bank.markdown(rows), ""]


CAMPAIGN_N, CAMPAIGN_SEED = 40, 1


def _detectors() -> list[str]:
    """The ATDNN, its rivals (the GRU when `acsflow fdi train-gru` has written it) and the
    ATDNN confirmed by the linear model."""
    from acsflow.fdi.observers.detectors import gru_dir

    names = ["atdnn", "linear", "baseline"]
    if all(os.path.isfile(os.path.join(gru_dir(), f"{a}_gru.npz")) for a in AXES):
        names.append("gru")
    return names + ["atdnn&linear"]


def campaign_section(models_dir: str) -> list[str]:
    from acsflow.fdi_commands import campaign as cli_campaign

    names = _detectors()
    scores, scenarios, checks = cli_campaign.run_campaign(CAMPAIGN_N, CAMPAIGN_SEED, names,
                                                          models_dir)
    text = cli_campaign.markdown(scores, scenarios, checks, 3 * len(one_axis.check_cases("yaw")))
    return ["## Beyond the thesis: Monte Carlo campaign and rival detectors", "",
            f"`acsflow fdi campaign --n {CAMPAIGN_N} --seed {CAMPAIGN_SEED} --detectors "
            f"{','.join(names)}`: random fault schedules (fdi/scenarios/campaign.py: 0-2 faults "
            "per scenario on random axes, kinds and magnitudes, some overlapping in time), random "
            "setpoints 2.5-7.5 deg and wheel speeds 20-30 rad/s. Rivals: 'linear' = the "
            "linear wheel model driven by the referenced command (python-control; "
            "fdi/observers/linear.py), 'gru' = a GRU observer (8 hidden) trained on the same data, "
            "'baseline' = the 6-s command minus the trim (V), each with thresholds built the "
            "same way; 'atdnn&linear' = the ATDNN confirmed by the linear model (a fault "
            "declared after 20 min outside both bands, fdi/observers/detectors.py).", "", text, ""]


ENVELOPE_CAMPAIGN = (100, 1)
"""(scenarios, seed) of the envelope campaign this document reports (`make envelope-campaign`)."""
ENVELOPE_MARKERS = ("<!-- envelope campaign -->", "<!-- /envelope campaign -->")


def envelope_section() -> list[str]:
    """The three-axis campaign over the operating envelope (issue #15), scored from its
    cached batches (fdi/studies/envelope_campaign.py; nothing is simulated here: `make
    envelope-campaign` runs them), between ENVELOPE_MARKERS so ``--only envelope`` can
    refresh it alone."""
    from acsflow.fdi.studies import envelope_campaign

    n, seed = ENVELOPE_CAMPAIGN
    try:
        text = envelope_campaign.report(n, seed, done_only=True, progress=False,
                                        out=os.path.join(REPO, "out", "fdi"))
    except ValueError as exc:  # no batch cached yet
        text = f"(not run here: {exc}; `make envelope-campaign` runs it)\n"
    return [ENVELOPE_MARKERS[0],
            "## Beyond the thesis: the operating envelope, every detector x decision rule", "",
            "The thesis's scenarios hold setpoints of 2.5-7.5 deg at 20-30 rad/s. The "
            "envelope (fdi/scenarios/envelope.yaml) adds setpoints and slews both ways over "
            "+-10 deg, wheel speeds of either sign 5-60 rad/s, sustained torques up to "
            "+-1e-4 N m per axis with momentum dumping, 0-40 degC and sigma up to 2x, on "
            "the coupled three axes. Campaign: `make envelope-campaign` (`acsflow fdi "
            f"campaign --envelope --n {n} --seed {seed}`), random 3000-min scenarios with "
            "overlapping V_bus and current faults on all wheels, every detector x rule of "
            "fdi/studies/campaign_diagram.CHAINS (physics and physics_cusum decided in the "
            "loop of diagrams/fdi/campaign.yaml, the rivals on its logged telemetry). "
            "Detectors: 'physics' = the wheel's torque law with the bearing temperature "
            "(PhysicsWheelObserver), 'atdnn_envelope' = the thesis's 6x3x1 ATDNN trained "
            "over the envelope, '@env' = a rival's curves designed on the envelope's "
            "design runs, '_cusum' = the sequential rule (CusumDecision) instead of the "
            "20-min rule. Design, unseen fault-free runs, per-class fault runs, severity "
            "and the plot: [docs/envelope.md](envelope.md) (`make envelope`, "
            "`make atdnn-envelope`).", "", text.rstrip(), "",
            "![detection delay against false alarms](envelope_campaign.png)",
            ENVELOPE_MARKERS[1], ""]


def refresh_envelope(path: str) -> None:
    """Replace the ENVELOPE_MARKERS block of ``path`` (an existing results.md) with a new
    :func:`envelope_section`; appended before the notes when the file has none."""
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    block = "\n".join(envelope_section()) + "\n"  # as main() joins it: one blank line after
    lo, hi = (text.find(m) for m in ENVELOPE_MARKERS)
    if lo >= 0 and hi > lo:
        text = text[:lo] + block + text[hi + len(ENVELOPE_MARKERS[1]):].lstrip("\n")
    else:
        raise ValueError(f"{path}: no {ENVELOPE_MARKERS[0]} block: regenerate it whole")
    _write(path, text)


def _t(x) -> str:
    return "-" if x is None or (isinstance(x, float) and np.isnan(x)) else f"{x:.1f}"


def _write(path: str, text: str) -> None:
    from acsflow.runtime.results import atomic_write

    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    atomic_write(path, lambda fh: fh.write(text.encode()))


HEADER = """# Results: the thesis's chapter 4 reproduced, side by side

Generated by `make results` (`python -m acsflow.results_doc`) from the committed
observers `models/{roll,pitch,yaw}.npz` (6x3x1 ATDNN, 33 weights + 33 delays, the
'referenced' input: command minus the friction trim at the sample's mean wheel speed; see
models/README.md and docs/atdnn.md) and the thesis's tables as extracted in
`../shared/reference/thesis_tables/`. Do not edit: regenerate.

Detector: residual = measured - estimated 6-s reaction torque; 25-min moving average
(250 samples; training approach 305); threshold curves mean + alpha x std over fault-free
runs as functions of the time since the last setpoint change, the std floored by the
pooled steady-state spread (beyond the thesis: fdi/decision/thresholds.py); alpha searched for no
false alarm on the design runs x 1.25, never below the thesis's (+5/-5; +25/-9); a fault
is declared after 20 min outside the band.
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(REPO, "docs", "results.md"))
    ap.add_argument("--models", default=os.path.join(REPO, "models"))
    ap.add_argument("--only", choices=("envelope",),
                    help="refresh one section of an existing --out (envelope: the envelope "
                         "campaign's, from its cached batches)")
    args = ap.parse_args(argv)
    if args.only == "envelope":
        refresh_envelope(args.out)
        print(f"refreshed the envelope section of {args.out}", file=sys.stderr)
        return 0
    folder = os.path.join(os.path.dirname(os.path.abspath(args.out)), "results")
    if not os.path.isfile(os.path.join(compare.THESIS_DIR, "tables_4_1_to_4_4.csv")):
        print(f"acsflow: error: the thesis's tables are not in {compare.THESIS_DIR} (set "
              "ACSFLOW_THESIS_TABLES to the folder with tables_4_1_to_4_4.csv)",
              file=sys.stderr)
        return 2
    det = Detector.named("atdnn", args.models)
    ths = {axis: one_axis.design_thresholds(det, axis) for axis in AXES}
    lines = [HEADER]
    lines += false_alarm_section(det, ths)
    lines += tables_section(det, ths, folder)
    lines += knife_edge_section(det, ths)
    lines += robustness_section(det, ths)
    lines += isolation_section(det)
    lines += case_section(det)
    lines += healthy_axis_section(args.models)
    lines += bank_section(det)
    lines += campaign_section(args.models)
    lines += envelope_section()
    notes = os.path.join(REPO, "docs", "results_notes.md")
    if os.path.isfile(notes):
        with open(notes) as fh:
            lines += [fh.read()]
    _write(args.out, "\n".join(lines).rstrip() + "\n")
    print(f"wrote {args.out} and {folder}/", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
