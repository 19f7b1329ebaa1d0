"""``acsflow info|plot|export|step-info RESULT``: look at a result file without writing
code. Times (``--from``, ``--to``) are seconds, or quantities: ``'100 min'``."""

from __future__ import annotations

import os

import numpy as np

from acsflow.errors import CLIError


def _load(path: str):
    """The result file ``path`` through the safe reader ``rerun`` uses: a file that is no
    .npz archive is refused before numpy reads it (never numpy's pickle hint)."""
    from acsflow.runtime.labelled import Result
    from acsflow.runtime.results import npz_problem

    if not os.path.isfile(path):
        raise CLIError(f"{path}: no such result file")
    problem = npz_problem(path)
    if problem:
        raise CLIError(f"{path}: not a result file ({problem})")
    try:
        return Result.load(path)
    except Exception as exc:  # noqa: BLE001 - any unreadable file: one line
        raise CLIError(f"{path}: not a result file ({' '.join(str(exc).split())})") from None


def _check_out(args) -> None:
    """``--out`` as ``run`` checks it: writable, and not the result file it reads."""
    from acsflow.runtime.outputs import OutputError, check_writable, refuse_inputs

    try:
        refuse_inputs(args.out, "--out", [(args.result, "the result file")])
        check_writable(args.out, "--out")
    except OutputError as exc:
        raise CLIError(str(exc)) from None


def _written(write, args) -> None:
    """``write(--out)`` (atomic: runtime/results.atomic_write); a failed write is one line
    naming ``--out`` and the cause."""
    try:
        write(args.out)
    except OSError as exc:
        raise CLIError(f"--out {args.out}: cannot write it "
                       f"({exc.strerror or type(exc).__name__})") from None


def cmd_info(args) -> int:
    result = _load(args.result)
    if args.scenarios is None:
        if args.error or args.start is not None or args.end is not None:
            raise CLIError("--error, --from and --to go with --scenarios")
        print(result.summary(args.result))
        return 0
    try:
        print(scenario_table(result, args.scenarios, args.error or [], args.start, args.end))
    except ValueError as exc:
        raise CLIError(f"{args.result}: {exc}") from None
    return 0


def scenario_table(result, patterns, errors, start_s=None, end_s=None) -> str:
    """Per scenario (rows) and signal: the final value and the largest |value| within the
    window; per ``A-B`` of ``errors``: the largest |A - B| (``body.angle-setpoint.angle``)."""
    from acsflow.runtime.results import window

    keep = window(result.time, start_s, end_s)
    keys = result.signal_names(patterns or list(result.signals))
    pairs = []
    for pair in errors:
        a, sep, b = pair.partition("-")
        if not sep:
            raise ValueError(f"--error {pair!r}: expected SIGNAL-REFERENCE")
        ka, kb = result.signal_names([a])[0], result.signal_names([b])[0]
        if result.signals[ka].shape != result.signals[kb].shape:
            raise ValueError(f"--error {pair!r}: {ka} and {kb} differ in shape")
        pairs.append((ka, kb))
    def parts(key, v):  # (name, (time, scenario) values) per component
        flat = v.reshape(v.shape[0], v.shape[1], -1)
        return [(key if v.ndim == 2 else f"{key}[{c}]", flat[:, :, c])
                for c in range(flat.shape[2])]

    def largest(vals):
        return [f"{np.nanmax(np.abs(vals[:, b])):.6g}" for b in range(vals.shape[1])]

    cells = []  # (heading, a text per scenario)
    for key in keys:
        for name, vals in parts(key, result.signals[key][keep]):
            unit = result.units.get(key) or "any"
            cells.append((f"{name} [{unit}] final",
                          [f"{vals[-1, b]:.6g}" for b in range(vals.shape[1])]))
            cells.append(("max|x|", largest(vals)))
    for ka, kb in pairs:
        for name, vals in parts(f"{ka}-{kb}", (result.signals[ka] - result.signals[kb])[keep]):
            cells.append((f"max|{name}| [{result.units.get(ka) or 'any'}]", largest(vals)))
    t, labels = result.time[keep], result.labels()
    head = [f"{len(labels)} scenario(s), t = {t[0]:g}-{t[-1]:g} s: final value and max |x| "
            "per signal" + ("; max |A-B| per --error" if pairs else "")]
    lw = max(len(x) for x in labels) + 2
    widths = [max(len(h), *(len(x) for x in col)) + 2 for h, col in cells]
    lines = head + ["".join(["scenario".ljust(lw)] + [h.rjust(w) for (h, _), w in
                                                        zip(cells, widths, strict=True)])]
    for b, label in enumerate(labels):
        lines.append("".join([label.ljust(lw)] + [col[b].rjust(w) for (_, col), w in
                                                    zip(cells, widths, strict=True)]))
    return "\n".join(lines)


def cmd_step_info(args) -> int:
    result = _load(args.result)
    try:
        key = result.signal_names([args.signal])[0]
        picks = result.select(args.scenario)
        labels = result.labels()
        unit = result.units.get(key) or "any"
        for b in picks:
            info = result.step_info(key, b, args.component,
                                    final=value_in(args.final, result.units.get(key)),
                                    initial=value_in(args.initial, result.units.get(key)),
                                    settling=args.settling,
                                    start_s=args.start, end_s=args.end)
            name = f"{labels[b]}: " if result.batch > 1 else ""
            print(f"{name}{key} [{unit}] step to {info['SteadyStateValue']:.6g}: overshoot "
                  f"{info['Overshoot']:.2f} %, rise time {info['RiseTime']:.4g} s (10-90 %), "
                  f"settling time {info['SettlingTime']:.4g} s (within "
                  f"{100 * args.settling:g} %), peak {info['Peak']:.6g} at "
                  f"{info['PeakTime']:.4g} s")
    except ValueError as exc:
        raise CLIError(f"{args.result}: {exc}") from None
    return 0


def cmd_plot(args) -> int:
    from acsflow.runtime.plots import plot

    if os.path.splitext(args.out)[1].lower() not in (".png", ".svg", ".pdf"):
        raise CLIError(f"--out {args.out}: FILE.png, .svg or .pdf")
    _check_out(args)
    result = _load(args.result)
    try:
        plot(result, args.signals, args.scenario, out=args.out, time=args.time,
             overlay=args.overlay, start_s=args.start, end_s=args.end)
    except OSError as exc:
        raise CLIError(f"--out {args.out}: cannot write it "
                       f"({exc.strerror or type(exc).__name__})") from None
    except ValueError as exc:
        raise CLIError(f"{args.result}: {exc}") from None
    print(f"wrote {args.out}")
    return 0


def cmd_export(args) -> int:
    ext = os.path.splitext(args.out)[1].lower()
    if ext not in (".csv", ".nc", ".netcdf"):
        raise CLIError(f"--out {args.out}: FILE.csv or FILE.nc (NetCDF)")
    _check_out(args)
    result = _load(args.result)
    if args.signals:
        try:
            keep = result.signal_names(args.signals)
        except ValueError as exc:
            raise CLIError(f"{args.result}: {exc}") from None
        result.signals = {k: result.signals[k] for k in keep}
    _written(result.to_csv if ext == ".csv" else result.to_netcdf, args)
    print(f"wrote {args.out}: {len(result.signals)} signals x {len(result.time)} samples x "
          f"{result.batch} scenario(s)")
    return 0


def window_args(p) -> None:
    p.add_argument("--from", dest="start", type=seconds, metavar="T",
                   help="from this time (s, or e.g. '100 min')")
    p.add_argument("--to", dest="end", type=seconds, metavar="T",
                   help="up to this time (s, or e.g. '2 h')")


def add_parsers(sub) -> None:
    p = sub.add_parser("info", help="a result file's signals, units, shapes, scenarios and "
                                    "manifest; --scenarios: a table per scenario")
    p.add_argument("result", help="FILE.npz written by `acsflow run --out`")
    p.add_argument("--scenarios", nargs="*", metavar="SIGNAL",
                   help="a table: per scenario and signal (these, or globs; default all) "
                        "the final value and max |x|")
    p.add_argument("--error", action="append", metavar="SIGNAL-REFERENCE",
                   help="--scenarios: also max |SIGNAL - REFERENCE| (repeatable), e.g. "
                        "body.angle-setpoint.angle")
    window_args(p)
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("step-info", help="step-response metrics of a signal "
                                         "(python-control step_info)")
    p.add_argument("result", help="FILE.npz written by `acsflow run --out`")
    p.add_argument("signal", help="block.port")
    p.add_argument("--scenario", action="append", metavar="B|KEY=VALUE",
                   help="only these scenarios (default all)")
    p.add_argument("--component", type=int, help="of a vector signal")
    p.add_argument("--final", help="the value stepped to (default: the last; a number in the "
                                   "signal's unit or a quantity, '5 deg')")
    p.add_argument("--initial", help="the value stepped from (default: the first)")
    p.add_argument("--settling", type=float, default=0.05,
                   help="settling band, a fraction of the step (default 0.05)")
    window_args(p)
    p.set_defaults(func=cmd_step_info)

    p = sub.add_parser("plot", help="plot signals of a result file")
    p.add_argument("result", help="FILE.npz written by `acsflow run --out`")
    p.add_argument("signals", nargs="+", metavar="SIGNAL", help="block.port, or a glob")
    p.add_argument("--scenario", action="append", metavar="B|KEY=VALUE",
                   help="only these scenarios (an index, or a swept value); repeatable")
    p.add_argument("--time", choices=("s", "min", "h"),
                   help="time axis unit (default: by the run's length)")
    p.add_argument("--overlay", action="store_true", help="every signal on one axes")
    window_args(p)
    p.add_argument("--out", default="plot.png", help="FILE.png, .svg or .pdf")
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("export", help="a result file as CSV or NetCDF (xarray)")
    p.add_argument("result", help="FILE.npz written by `acsflow run --out`")
    p.add_argument("signals", nargs="*", metavar="SIGNAL", help="only these (default: all)")
    p.add_argument("--out", required=True, help="FILE.csv or FILE.nc")
    p.set_defaults(func=cmd_export)


def seconds(text: str) -> float:
    """A time option in s: a number, or a quantity (``'100 min'``, ``'2 h'``)."""
    from acsflow.runtime.units import registry

    try:
        q = registry().Quantity(text)
        value = float(q.to("s").magnitude) if not q.dimensionless else float(q.magnitude)
    except Exception:  # noqa: BLE001 - argparse reports it in one line
        import argparse

        raise argparse.ArgumentTypeError(f"{text!r} is not a time (seconds, or e.g. "
                                         "'100 min')") from None
    return value


def value_in(text: str | None, unit: str | None) -> float | None:
    """A value option in a signal's unit: a number, or a quantity converted (``'5 deg'``
    for a signal in rad); ValueError when it does not convert."""
    if text is None:
        return None
    from acsflow.runtime.units import registry

    try:
        q = registry().Quantity(text)
    except Exception:  # noqa: BLE001 - any unreadable value: one line
        raise ValueError(f"{text!r} is not a number or a quantity") from None
    if q.unitless:
        return float(q.magnitude)
    try:
        return float(q.to(unit or "").magnitude)
    except Exception:  # noqa: BLE001 - pint's dimensionality errors
        raise ValueError(f"{text!r} is not in the signal's unit {unit or 'any'}") from None
