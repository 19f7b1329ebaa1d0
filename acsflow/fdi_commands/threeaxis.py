"""``acsflow fdi isolation|case``: three observers on the coupled three-axis ACS.

    acsflow fdi isolation                      # section 4.1.3, diagrams/isolation.yaml
    acsflow fdi case F1|F2 [--case 1|2|3]      # section 4.2, diagrams/patterns/*.yaml
    acsflow fdi case FILE.yaml                 # any scenarios (diagrams/scenarios/)
    acsflow fdi case ... --executor dask [--dask tcp://HOST:PORT]   # its runs on Dask

Detectors in the loop (diagrams/fdi/acs.yaml): the ATDNNs of models/roll.npz, pitch.npz,
yaw.npz (``--models DIR``), or a rival on every axis (``--detector linear|baseline|gru``,
``A&B``), each with the recall thresholds of its axis's design runs (fdi/studies/one_axis.py); the
patterns' default ATDNNs decide with the committed curves of the pattern files. Writes
Markdown, a PNG and a Rerun recording into ``--out`` (default out/fdi) and prints every
declared fault against the truth.
"""

from __future__ import annotations

import os

import numpy as np

from acsflow.errors import CLIError
from acsflow.fdi.decision.scoring import already_flagged, declarations
from acsflow.fdi.observers.detectors import MODELS_DIR, SPEC, Detector, known
from acsflow.fdi.plant import AXES
from acsflow.fdi.signals import Sweep
from acsflow.fdi.vocabulary import match

CURVES_NEED_DETECTOR = ("--curves needs --detector (the pattern's own ATDNNs read their "
                        "committed curves)")


def _errors(func, args, *rest):
    """``func(*rest)`` with a missing model file as a one-line CLIError."""
    try:
        return func(*rest)
    except ValueError as exc:
        raise CLIError(f"--detector {args.detector}: {exc} (make models writes "
                       f"{args.models}/AXIS.npz, acsflow fdi train-gru the GRUs)") from None


def report_lines(pairs, extra, views=None, b: int = 0) -> list[str]:
    lines = ["| axis | fault | onset (min) | removal (min) | declared (min) | delay (min) "
             "| excursion began (min) | class |", "|---|---|---|---|---|---|---|---|"]
    for m in pairs:
        f, d = m.fault, m.declaration
        up = already_flagged(views, b, f) if views is not None and d is None else None
        if d is not None:
            dec = f"{d.time_min:.1f} | {m.delay_min:.1f} | {d.onset_min:.1f} | {d.magnitude}"
        elif up is not None:
            dec = f"flag already up (since {up:.1f}) | - | - | -"
        else:
            dec = "not declared | - | - | -"
        removal = "-" if f.removal_min is None else f"{f.removal_min:g}"
        lines.append(f"| {f.axis} | {f.applied} | {f.onset_min:g} | {removal} | {dec} |")
    lines += ["", f"Declarations matching no fault (false alarms): {len(extra)}"
              + "".join(f"; {d.axis} at t = {d.time_min:.1f} min" for d in extra)]
    return lines


def cmd_isolation(args) -> int:
    from acsflow.fdi.decision import views
    from acsflow.fdi.studies import three_axis

    sw = _errors(three_axis.isolation, args, Detector.named(args.detector, args.models),
                 "isolation", not args.quiet)
    decided = views.views(sw)
    faults = three_axis.isolation_faults()
    lines = ["# Fault isolation (section 4.1.3): roll V_bus 8 -> 3 V at 80 min, pitch current "
             "1 -> 0.3 A at 120 min, yaw healthy", ""]
    for b, c in enumerate(sw.cases):
        pairs, extra = match(declarations(decided, b), faults)
        lines += [f"## all axes at {c['setpoint_deg']:g} deg", ""]
        lines += report_lines(pairs, extra, decided, b)
        lines += [""]
    os.makedirs(args.out, exist_ok=True)
    stem = os.path.join(args.out, "isolation" + _suffix(args))
    _write(stem + ".md", "\n".join(lines) + "\n")
    figure(sw, {args.detector: decided}, 1, stem + ".png",
           "isolation, 5 deg: faults on roll (80 min) and pitch (120 min), yaw healthy; "
           f"detector {args.detector}")
    recording(sw, stem + ".rrd", "isolation",
              {f"sp{c['setpoint_deg']:g}".replace(".", "p"): b for b, c in enumerate(sw.cases)},
              labels={"fdi": args.detector})
    print("\n".join(lines))
    print(f"wrote {stem}.md, .png, .rrd")
    return 0


def pattern_detector(args) -> Detector | None:
    """None for the pattern diagram's own detectors (the ATDNN with the committed models),
    else the detector to put in its slot."""
    from acsflow.fdi.observers.detectors import MODELS_DIR

    own = args.detector == "atdnn" and os.path.abspath(args.models) == MODELS_DIR
    return None if own else Detector.named(args.detector, args.models)


def cmd_scenarios(args) -> int:
    """``acsflow fdi case FILE.yaml``: every scenario of a scenario file as one batch."""
    from acsflow.fdi.decision import scoring, views
    from acsflow.fdi.scenarios import files as scenario_files
    from acsflow.fdi.studies import three_axis
    from acsflow.runtime.errors import DiagramError

    try:
        sf = scenario_files.load(args.pattern)
    except DiagramError as exc:
        raise CLIError(str(exc)) from None
    if sf.array is not None:  # a wheel array: fdi/studies/recovery.py
        from acsflow.fdi_commands.recovery import cmd_array_scenarios

        return cmd_array_scenarios(args, sf)
    if args.curves and pattern_detector(args) is None:
        raise CLIError(CURVES_NEED_DETECTOR)
    _refuse_size(sf, args)
    _check_curves(args, three_axis.SCENARIO_DIAGRAM)
    sw = _errors(three_axis.scenario_study, args, sf, pattern_detector(args), not args.quiet,
                 args.curves)
    decided = views.views(sw)
    stem = os.path.join(args.out, os.path.splitext(os.path.basename(sf.path))[0]
                        + _suffix(args))
    lines = [f"# Scenarios of {sf.path}, three {args.detector} detectors", ""]
    found, alarms = [], []
    for b, sc in enumerate(sf.scenarios):
        pairs, extra = match(declarations(decided, b), list(sc.faults))
        lines += [f"## {sc.name}", ""] + report_lines(pairs, extra, decided, b) + [""]
        f, a = scoring.rows(decided, b, list(sc.faults))
        found += f
        alarms += a
    os.makedirs(args.out, exist_ok=True)
    _write(stem + ".md", "\n".join(lines) + "\n")
    scoring.write_csv(found, stem + "_faults.csv")
    scoring.write_csv(alarms, stem + "_false_alarms.csv")
    runs = {sc.name: b for b, sc in enumerate(sf.scenarios)}
    recording(sw, stem + ".rrd", "scenarios", runs, labels={"fdi": args.detector})
    figure(sw, {args.detector: decided}, runs, stem + ".png",
           f"{os.path.basename(sf.path)}: every scenario, detector {args.detector}")
    print("\n".join(lines))
    print(f"wrote {stem}.md, .png, .rrd, _faults.csv, _false_alarms.csv")
    return 0


def cmd_case(args) -> int:
    from acsflow.fdi.decision import scoring, views
    from acsflow.fdi.studies import attitude, three_axis

    args.pattern = _pattern(args.pattern)
    if args.pattern.endswith((".yaml", ".yml")):
        return cmd_scenarios(args)
    cases = tuple(args.case) if args.case else (1, 2, 3)
    if args.curves and pattern_detector(args) is None:
        raise CLIError(CURVES_NEED_DETECTOR)
    _check_curves(args, three_axis.pattern_path(args.pattern))
    sw = _errors(three_axis.case_study, args, args.pattern, (1, 2, 3), pattern_detector(args),
                 not args.quiet, args.curves)
    decided = views.views(sw)
    lines = [f"# Fault pattern {args.pattern} (section 4.2), three {args.detector} detectors",
             ""]
    for case in cases:
        b = case - 1
        pairs, extra = match(declarations(decided, b), three_axis.truth(args.pattern, case))
        faulty = ", ".join(three_axis.CASES[case])
        lines += [f"## case {case}: faulty wheels {faulty}", ""]
        lines += report_lines(pairs, extra, decided, b)
        held = attitude.summarise(sw.time_min, sw["acs.angle"][b], sw["acs.setpoint"][b],
                                  three_axis.truth(args.pattern, case))
        lines += ["", "Attitude:", "", *held.lines(three_axis.CASES[case]), ""]
    os.makedirs(args.out, exist_ok=True)
    stem = os.path.join(args.out, f"case_{args.pattern}" + _suffix(args))
    _write(stem + ".md", "\n".join(lines) + "\n")
    scored = [scoring.rows(decided, c - 1, three_axis.truth(args.pattern, c)) for c in cases]
    scoring.write_csv([r for f, _ in scored for r in f], stem + "_faults.csv")
    scoring.write_csv([a for _, e in scored for a in e], stem + "_false_alarms.csv")
    figure(sw, {args.detector: decided}, cases[0] - 1, stem + ".png",
           f"{args.pattern} case {cases[0]} (faulty: {', '.join(three_axis.CASES[cases[0]])}), "
           f"detector {args.detector}")
    recording(sw, stem + ".rrd", f"case_{args.pattern}", {f"case{c}": c - 1 for c in cases},
              labels={"fdi": args.detector})
    print("\n".join(lines))
    print(f"wrote {stem}.md, .png, .rrd, _faults.csv, _false_alarms.csv")
    return 0


def cmd_declared(args) -> int:
    """The declarations a pattern run's own detectors made (fdi.flag in its --out file),
    matched against the pattern's faults when --pattern is given."""
    from acsflow.fdi.decision import views as fdi_views
    from acsflow.fdi.studies import attitude, three_axis
    from acsflow.runtime.results import Results

    try:
        sw = Sweep.of_results(Results.load(args.result))
        views = fdi_views.run_views(sw, args.axis)
    except (OSError, ValueError, KeyError) as exc:
        raise CLIError(f"{args.result}: not the result of a run with detectors "
                       f"({type(exc).__name__}: {exc})") from None
    lines = []
    for b in range(len(sw.cases)):
        declared = declarations(views, b)
        truth = [f for f in three_axis.truth(args.pattern, args.case) if f.axis in views] \
            if args.pattern else []
        if args.pattern:
            pairs, extra = match(declared, truth)
            lines += [f"## scenario {b}: {args.pattern} case {args.case}", ""]
            lines += report_lines(pairs, extra, views, b) + [""]
        else:
            lines += [f"## scenario {b}", ""] + [
                f"{d.axis}: declared at {d.time_min:.1f} min (excursion from "
                f"{d.onset_min:.1f} min, {d.magnitude})" for d in declared] + [""]
        if "acs.angle" in sw.signals and "acs.setpoint" in sw.signals:
            held = attitude.summarise(sw.time_min, sw["acs.angle"][b], sw["acs.setpoint"][b],
                                      truth)
            faulty = three_axis.CASES[args.case] if args.pattern else ()
            lines += ["Attitude:", "", *held.lines(faulty), ""]
        if "acs.wheel_speed" in sw.signals:
            w = sw["acs.wheel_speed"][b]
            lines += ["Wheel speeds (rad/s), min ... max: " + ", ".join(
                f"{a} {w[:, i].min():.1f} ... {w[:, i].max():.1f}" for i, a in enumerate(AXES)),
                ""]
    print("\n".join(lines))
    if args.rerun:
        runs = {f"scenario{b}": b for b in range(len(sw.cases))}
        if "fdi.flag" in sw.signals:
            recording(sw, args.rerun, "run", runs)
        else:
            from acsflow.fdi.reports import recording as rec

            rec.write(args.rerun, "run", sw.time_s,
                      {label: {args.axis: rec.axis_series(sw, b)} for label, b in runs.items()})
        print(f"wrote {args.rerun}")
    return 0


def _pattern(text: str) -> str:
    """F1, F2 or an existing scenario file; else one line (CLIError)."""
    if text in ("F1", "F2"):
        return text
    if text.endswith((".yaml", ".yml")):
        if os.path.isdir(text):
            raise CLIError(f"{text}: is a folder, not a scenario file")
        if not os.path.isfile(text):
            raise CLIError(f"{text}: no such scenario file")
        return text
    raise CLIError(f"{text!r} is neither F1, F2 nor a scenario file (FILE.yaml)")


def _check_curves(args, diagram: str) -> None:
    """``--curves`` files that belong to another detector, model or axis than their slot
    are one line before anything runs (fdi/observers/identity.py)."""
    from acsflow.fdi.observers.identity import slot_problems
    from acsflow.fdi.registry import REGISTRY
    from acsflow.fdi.studies import three_axis
    from acsflow.runtime.errors import DiagramError
    from acsflow.runtime.loader import load_diagram

    if not args.curves or pattern_detector(args) is None:
        return
    over = _errors(three_axis.slot, args, pattern_detector(args), False, args.curves)
    try:
        problems = slot_problems(load_diagram(diagram, REGISTRY, [over]))
    except DiagramError as exc:
        raise CLIError(str(exc)) from None
    if problems:
        raise CLIError(f"--curves {args.curves}: {problems[0][1]}")


def _refuse_size(sf, args) -> None:
    """Sizes before work: a scenario file whose batch would need more memory than the
    machine has is refused in one line (runtime/sizes.py), unless --yes."""
    from acsflow.fdi.registry import REGISTRY
    from acsflow.fdi.scenarios import parameters
    from acsflow.fdi.studies import three_axis
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram
    from acsflow.runtime.sizes import refusal

    if len(sf.scenarios) < 2 or args.yes:
        return
    one = resolve(load_diagram(three_axis.SCENARIO_DIAGRAM, REGISTRY,
                               [parameters.acs(sf.scenarios[0], sf.duration_min, "acs.")],
                               60.0 * sf.duration_min))
    problem = refusal(one, len(sf.scenarios), sf.path)
    if problem:
        raise CLIError(problem + "; split the file (or --yes to try anyway)")


def detector_name(text: str) -> str:
    """argparse type: a detector name of fdi/observers/detectors.py (``A`` or ``A&B``)."""
    import argparse

    if not known(text):
        raise argparse.ArgumentTypeError(f"unknown detector {text!r} (choose from "
                                         f"{', '.join(SPEC)}, or A&B)")
    return text


def _suffix(args) -> str:
    """Output name suffix: none for the ATDNN, ``_NAME`` for another detector."""
    return "" if args.detector == "atdnn" else "_" + args.detector.replace("&", "_and_")


def _write(path: str, text: str) -> None:
    from acsflow.runtime.results import atomic_write

    atomic_write(path, lambda fh: fh.write(text.encode()))


def figure(sw, detectors: dict, runs, path: str, title: str) -> None:
    """A column per axis; per run (``runs``: label -> scenario, or one scenario index) a row
    of attitude and setpoint and a row per detector (``detectors``: title -> its views)
    with its filtered residual, band, flag and the applied fault (fdi/reports/residual_plot.py)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from acsflow.fdi.reports import residual_plot
    from acsflow.runtime.results import atomic_write

    runs = runs if isinstance(runs, dict) else {"": runs}
    t = sw.time_min
    rows = len(runs) * (1 + len(detectors))
    fig, ax = plt.subplots(rows, len(AXES), figsize=(15, 1.0 + 2.3 * rows), sharex=True,
                           squeeze=False)
    for r, (label, b) in enumerate(runs.items()):
        top = r * (1 + len(detectors))
        for i, axis in enumerate(AXES):
            a = ax[top, i]
            a.plot(t, np.degrees(sw["acs.angle"][b, :, i]), lw=0.8, label="attitude")
            a.plot(t, np.degrees(sw["acs.setpoint"][b, :, i]), "k--", lw=0.6,
                   label="setpoint")
            a.set_title(f"{label}: {axis}" if label else axis, fontsize=9)
            a.set_ylabel("attitude (deg)")
            applied = (sw["acs.v_bus"][b, :, i] < 8.0) | (sw["acs.i_max"][b, :, i] < 1.0)
            for k, (name, views) in enumerate(detectors.items()):
                residual_plot.draw(ax[top + 1 + k, i], t, views[axis], b, applied, name)
    for a in ax.ravel():
        a.grid(alpha=0.3)
        a.legend(fontsize=6, loc="upper right")
    for a in ax[-1]:
        a.set_xlabel("time (min)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=80))
    plt.close(fig)


def recording(sw, path: str, name: str, runs: dict[str, int], detectors: dict | None = None,
              labels: dict | None = None, plant=None) -> None:
    """Per run (label -> scenario) a tab, per wheel a column (fdi/reports/recording.py);
    ``detectors``: name -> logged prefix (default the ``fdi.`` detectors, ``labels``
    their titles), ``plant``: the wheel's panels (default all)."""
    from acsflow.fdi.reports import recording as rec

    kw = {} if plant is None else {"plant": plant}
    rec.write(path, name, sw.time_s, {
        label: {axis: rec.axis_series(sw, b, rec.ACS_NAMES, i, detectors, **kw)
                for i, axis in enumerate(AXES)} for label, b in runs.items()}, labels)


def add_threeaxis_commands(sub) -> None:
    def common(p):
        p.add_argument("--models", default=MODELS_DIR,
                       help="folder with roll/pitch/yaw.npz (default: the package's models/)")
        p.add_argument("--out", default=os.path.join("out", "fdi"), help="output folder")
        p.add_argument("--quiet", action="store_true", help="no progress bar")
        p.add_argument("--detector", type=detector_name, default="atdnn",
                       help=f"residual generator on every axis: {', '.join(SPEC)}, or "
                            "A&B, A confirmed by B (e.g. 'atdnn&linear'; default: atdnn)")

    p = sub.add_parser("isolation", help="section 4.1.3: faults on roll and pitch, yaw clean")
    common(p)
    p.set_defaults(func=cmd_isolation)
    p = sub.add_parser("case", help="section 4.2: fault pattern F1 or F2 (cases 1-3), or "
                                    "the scenarios of a scenario file")
    p.add_argument("pattern", help="F1, F2 or a scenario file FILE.yaml "
                                   "(diagrams/scenarios/, fdi/scenarios/files.py)")
    p.add_argument("--yes", action="store_true",
                   help="run a scenario file even when its estimated memory exceeds the "
                        "machine's")
    p.add_argument("--case", type=int, choices=(1, 2, 3), action="append",
                   help="report this case (repeatable; default all three)")
    p.add_argument("--curves", help="threshold curves per axis, {axis} replaced (e.g. "
                                    "models/{axis}_envelope_thresholds.npz; default: designed "
                                    "on the one-axis thesis runs)")
    common(p)
    from acsflow.executor_options import executor_options, on_executor

    executor_options(p)
    p.set_defaults(func=on_executor(cmd_case))
    p = sub.add_parser("declared", help="the declarations in a pattern run's result file")
    p.add_argument("result", help="an --out file of acsflow run diagrams/patterns/F1.yaml")
    p.add_argument("--pattern", choices=("F1", "F2"), help="match against its faults")
    p.add_argument("--case", type=int, choices=(1, 2, 3), default=1)
    p.add_argument("--axis", choices=tuple(AXES), default="yaw",
                   help="the wheel of a one-axis result (diagrams/fdi/axis.yaml; default yaw)")
    p.add_argument("--rerun", help="also write a Rerun recording with the FDI blueprint")
    p.set_defaults(func=cmd_declared)
