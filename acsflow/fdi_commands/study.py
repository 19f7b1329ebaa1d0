"""``acsflow fdi thresholds|table|robustness|bank``: the one-axis studies (section 4.1, 1.4).

    acsflow fdi thresholds [--axis yaw] [--model models/yaw.npz|baseline|linear] [--approach recall]
    acsflow fdi table vbus|current [--thresholds recall|training] [--axis yaw] [--model M]
    acsflow fdi robustness [--axis yaw] [--model M]
    acsflow fdi bank [--axis yaw] [--model M]         # setpoint ranges 0-10, 10-20, 20-30 deg
    acsflow fdi table vbus --detector physics_cusum   # any detector by name (--detector A&B)

Each writes into ``--out`` (default out/fdi): a Markdown table (also printed), a CSV with
every number, a PNG figure and a Rerun recording with a blueprint. Simulations are batched
and cached (runtime/runcache.py: $ACSFLOW_DATA, else ~/.cache/acsflow/data); a second call
with the same settings only decides.
"""

from __future__ import annotations

import os

import numpy as np

from acsflow.errors import CLIError


def observer(args):
    """The detector named by ``--detector`` (fdi/observers/detectors.SPECS or ``A&B``,
    its trained file from models/, or ``--model``), else by ``--model``: a trained file
    (its generator by its name, detectors.of_file), 'baseline' or 'linear'."""
    from acsflow.fdi.observers.detectors import MODELS_DIR, Detector, of_file

    if args.detector:
        det = Detector.named(args.detector, model=args.model)
    else:
        path = args.model or os.path.join(MODELS_DIR, f"{args.axis}.npz")
        if path in ("baseline", "linear"):
            return Detector.named(path)
        det = Detector.named(of_file(path), model=path)
    try:
        for i in range(1 + det.confirmed):
            det.part(i).model_of(args.axis)
    except ValueError as exc:
        raise CLIError(f"--detector {det.name}: {exc} (make models writes models/AXIS.npz, "
                       "acsflow fdi train-gru the GRUs)") from None
    return det


def _name(det) -> str:
    return os.path.basename(det.model) if det.model else det.name


def grid_of(args):
    """The one-axis study grid of a command: ``args.grid`` when a caller set one (a test's
    reduced grid), else the thesis's (fdi/studies/one_axis.py THESIS)."""
    from acsflow.fdi.studies import one_axis

    return getattr(args, "grid", None) or one_axis.THESIS


def thresholds(args, det, approach: str):
    """The detector's curves (one_axis.detector_curves: committed ones, or designed on the
    cached design runs), a copy written to the out folder; (curves, their file; a pair:
    A's curves and both files)."""
    from acsflow.fdi.studies import one_axis

    try:
        th, path = one_axis.detector_curves(det, args.axis, approach, progress=not args.quiet,
                                            grid=grid_of(args))
    except ValueError as exc:
        raise CLIError(f"--detector {det.name}: {exc}") from None
    if isinstance(th, tuple):
        return th[0], path
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, f"thresholds_{args.axis}_{approach}.npz")
    th.save(path)
    return th, path


def cmd_thresholds(args) -> int:
    from acsflow.fdi.studies import one_axis

    det = observer(args)
    th, path = thresholds(args, det, args.approach)
    grid = grid_of(args)
    check = one_axis.run(one_axis.check_cases(args.axis, grid),
                         f"check_{args.axis}_{args.approach}", det, args.axis, path,
                         progress=not args.quiet)
    fa = one_axis.false_alarms(check)
    committed = None if det.confirmed or args.approach != "recall" else \
        det.committed_curves(args.axis)
    source = (f"the committed curves {os.path.relpath(committed)} (designed on the envelope's "
              "runs)" if committed else
              f"{args.approach} thresholds from {len(one_axis.design_cases(args.axis, grid))} "
              f"fault-free runs (setpoints 2.5-7.5 deg x 20/25/30 rad/s x seeds "
              f"{grid.design_seeds})")
    print(f"{_name(det)} on {args.axis}: {source}: window {th.window}, alpha "
          f"{th.alpha_upper:+.2f} / {th.alpha_lower:+.2f}, std floor {th.std_floor:.3g}")
    print(f"false alarms on {len(check.cases)} unseen fault-free runs (seeds "
          f"{grid.check_seeds[0]}-{grid.check_seeds[-1]}, wheel speeds "
          "drawn in "
          f"20-30 rad/s): {int(fa.sum())}")
    print(f"wrote {path}")
    return 0


def cmd_table(args) -> int:
    from acsflow.fdi.reports import tables
    from acsflow.fdi.studies import one_axis

    det = observer(args)
    th, path = thresholds(args, det, args.thresholds)
    sw = one_axis.run(one_axis.fault_cases(args.axis, args.kind, grid_of(args)),
                   f"faults_{args.axis}_{args.kind}_{args.thresholds}", det, args.axis, path,
                   progress=not args.quiet)
    rows = tables.fault_table(sw, args.kind)
    stem = os.path.join(args.out, f"table_{args.kind}_{args.thresholds}_{args.axis}")
    tables.write_csv(rows, stem + ".csv")
    text = tables.markdown(rows, args.kind)
    title = (f"# {args.kind} faults at t = 100 min, {args.axis}, {_name(det)}, "
             f"{args.thresholds} thresholds (window {th.window}, alpha "
             f"{th.alpha_upper:+.2f} / {th.alpha_lower:+.2f})\n\n")
    _write(stem + ".md", title + text + "\n")
    figure(sw, args.kind, stem + ".png", title.strip("# \n"))
    recording(sw, args.kind, stem + ".rrd", args.axis)
    print(title + text)
    print(f"wrote {stem}.md, .csv, .png, .rrd")
    return 0


def cmd_robustness(args) -> int:
    from acsflow.fdi.reports import tables
    from acsflow.fdi.studies import one_axis

    det = observer(args)
    _, path = thresholds(args, det, "recall")
    sw = one_axis.run(one_axis.noise_cases(args.axis, grid_of(args)), f"noise_{args.axis}", det,
                      args.axis, path, progress=not args.quiet)
    rows = tables.robustness_rows(sw)
    stem = os.path.join(args.out, f"robustness_{args.axis}")
    tables.write_csv(rows, stem + ".csv")
    text = tables.robustness_markdown(rows)
    _write(stem + ".md", f"# Ripple noise robustness, {args.axis}, {_name(det)}\n\n{text}\n")
    noise_figure(sw, stem + ".png", f"ripple noise raised, {args.axis}, {_name(det)}, "
                                    f"fault-free at {_middle(sw):g} deg")
    record_runs(sw, stem + ".rrd", "robustness", args.axis, {
        f"noise_plus{round(100 * (sw.cases[b].get('axis/wheel.ripple_scale', 1.0) - 1.0))}": b
        for b in _at(sw, _middle(sw))})
    print(text)
    print(f"wrote {stem}.md, .csv, .png, .rrd")
    return 0


def _middle(sw) -> float:
    """The middle setpoint of a sweep (4 deg of the thesis's 3, 4, 5)."""
    values = sorted({c["setpoint_deg"] for c in sw.cases})
    return values[len(values) // 2]


def _at(sw, setpoint: float) -> list[int]:
    return [b for b, c in enumerate(sw.cases) if c["setpoint_deg"] == setpoint]


def noise_figure(sw, path: str, title: str) -> None:
    """Filtered residuals of every ripple increase at the middle setpoint, with the band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from acsflow.fdi.studies.one_axis import decided
    from acsflow.runtime.results import atomic_write

    v = decided(sw)
    filt, up, lo = v.filtered, v.upper, v.lower
    t = sw.time_min
    fig, ax = plt.subplots(figsize=(9, 4))
    rows = _at(sw, _middle(sw))
    for b in rows:
        pct = round(100 * (sw.cases[b].get("axis/wheel.ripple_scale", 1.0) - 1.0))
        ax.plot(t, filt[b], lw=0.8, label=f"+{pct} %")
    ax.plot(t, up[rows[0]], "r--", lw=0.8, label="thresholds")
    ax.plot(t, lo[rows[0]], "r--", lw=0.8)
    late = t > 30
    span = np.concatenate([filt[rows][:, late].ravel(), up[rows[0], late], lo[rows[0], late]])
    pad = 0.2 * (span.max() - span.min() + 1e-12)
    ax.set_ylim(span.min() - pad, span.max() + pad)
    ax.set_xlabel("time (min)")
    ax.set_ylabel("filtered residual (N m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=4)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=90))
    plt.close(fig)


def cmd_bank(args) -> int:
    from acsflow.fdi.studies import bank

    det = observer(args)
    text = bank.markdown(bank.evaluate(args.axis, det, progress=not args.quiet))
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, f"bank_{args.axis}.md")
    _write(path, f"# Bank of detectors over 0-30 deg, {args.axis}, {_name(det)}\n\n{text}\n")
    print(text)
    print(f"wrote {path}")
    return 0


def _write(path: str, text: str) -> None:
    from acsflow.runtime.results import atomic_write

    atomic_write(path, lambda fh: fh.write(text.encode()))


def figure(sw, kind: str, path: str, title: str) -> None:
    """Filtered residual and band of every fault value at the middle setpoint (5 deg of
    2.5-7.5), one panel each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from acsflow.fdi.reports.tables import UNIT
    from acsflow.fdi.studies import one_axis
    from acsflow.runtime.results import atomic_write

    v = one_axis.decided(sw)
    rows = _at(sw, _middle(sw))
    t = sw.time_min
    fig, axes = plt.subplots(len(rows), 1, figsize=(9, 2.0 * len(rows)), sharex=True)
    head, unit, _ = UNIT[kind]
    for ax, b in zip(np.atleast_1d(axes), rows, strict=True):
        _, value = one_axis.fault_of(sw.cases[b])
        ax.plot(t, v.filtered[b], lw=1.0, label="filtered residual")
        ax.plot(t, v.upper[b], "r--", lw=0.8, label="thresholds")
        ax.plot(t, v.lower[b], "r--", lw=0.8)
        if v.flag[b].any():
            ax.fill_between(t, 0, 1, where=v.flag[b], transform=ax.get_xaxis_transform(),
                            color="orange", alpha=0.2, label="fault flag")
        for edge in (100, 120, 160):
            ax.axvline(edge, color="k", lw=0.5, ls=":")
        late = t > 60
        span = np.concatenate([v.filtered[b, late], v.upper[b, late], v.lower[b, late]])
        pad = 0.1 * (span.max() - span.min() + 1e-12)
        ax.set_ylim(span.min() - pad, span.max() + pad)
        ax.set_ylabel(f"{head} {value:g} {unit}", fontsize=8)
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].legend(fontsize=7, loc="upper left")
    np.atleast_1d(axes)[-1].set_xlabel("time (min); phases TP 100-120, IP 120-160, SS > 160")
    fig.suptitle(title + f", setpoint {_middle(sw):g} deg", fontsize=9)
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=90))
    plt.close(fig)


def record_runs(sw, path: str, name: str, axis: str, runs: dict[str, int]) -> None:
    """A Rerun recording of the labelled scenarios ``runs`` (label -> index) of a sweep."""
    from acsflow.fdi.reports import recording as rec

    rec.write(path, name, sw.time_s, {label: {axis: rec.axis_series(sw, b)}
                                      for label, b in runs.items()})


def recording(sw, kind: str, path: str, axis: str) -> None:
    """The fault runs at the middle setpoint, one per fault value."""
    from acsflow.fdi.reports.tables import UNIT
    from acsflow.fdi.studies import one_axis

    runs = {}
    for b in _at(sw, _middle(sw)):
        _, value = one_axis.fault_of(sw.cases[b])
        runs[f"{kind}_{value:g}{UNIT[kind][1]}".replace(".", "p")] = b
    record_runs(sw, path, f"table_{kind}", axis, runs)


def add_study_commands(sub) -> None:
    """Register thresholds, table and robustness under ``acsflow fdi``."""
    from acsflow.fdi.decision.thresholds import APPROACHES
    from acsflow.fdi.observers.detectors import SPEC
    from acsflow.fdi.plant import AXES
    from acsflow.fdi_commands.threeaxis import detector_name

    def common(p):
        p.add_argument("--axis", choices=tuple(AXES), default="yaw")
        p.add_argument("--detector", type=detector_name, default=None,
                       help=f"residual generator: {', '.join(SPEC)}, or A&B (default: "
                            "the generator of --model; committed curves for physics, "
                            "physics_cusum, atdnn_envelope)")
        p.add_argument("--model", help="observer model file (default models/AXIS.npz; "
                                       "a GRU: *_gru.npz), 'baseline' (command minus trim) "
                                       "or 'linear' (the linear wheel model)")
        p.add_argument("--out", default=os.path.join("out", "fdi"), help="output folder")
        p.add_argument("--quiet", action="store_true", help="no progress bar")

    p = sub.add_parser("thresholds", help="threshold curves from fault-free runs, "
                                          "checked on unseen ones")
    common(p)
    p.add_argument("--approach", choices=tuple(APPROACHES), default="recall")
    p.set_defaults(func=cmd_thresholds)

    p = sub.add_parser("table", help="Tables 4.1-4.4: one fault at t = 100 min by phase")
    p.add_argument("kind", choices=("vbus", "current"))
    common(p)
    p.add_argument("--thresholds", choices=tuple(APPROACHES), default="recall")
    p.set_defaults(func=cmd_table)

    p = sub.add_parser("robustness", help="Table 4.5: ripple noise +10..100 %%, false alarms")
    common(p)
    p.set_defaults(func=cmd_robustness)

    p = sub.add_parser("bank", help="one detector per setpoint range 0-10, 10-20, 20-30 deg")
    common(p)
    p.set_defaults(func=cmd_bank)

