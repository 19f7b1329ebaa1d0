"""``acsflow info|plot|export RESULT``: look at a result file without writing code."""

from __future__ import annotations

import os


def _load(path: str):
    """The result file ``path`` through the safe reader ``rerun`` uses: a file that is no
    .npz archive is refused before numpy reads it (never numpy's pickle hint)."""
    from acsflow.cli import CLIError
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
    from acsflow.cli import CLIError
    from acsflow.runtime.outputs import OutputError, check_writable, refuse_inputs

    try:
        refuse_inputs(args.out, "--out", [(args.result, "the result file")])
        check_writable(args.out, "--out")
    except OutputError as exc:
        raise CLIError(str(exc)) from None


def _written(write, args) -> None:
    """``write(--out)`` (atomic: runtime/results.atomic_write); a failed write is one line
    naming ``--out`` and the cause."""
    from acsflow.cli import CLIError

    try:
        write(args.out)
    except OSError as exc:
        raise CLIError(f"--out {args.out}: cannot write it "
                       f"({exc.strerror or type(exc).__name__})") from None


def cmd_info(args) -> int:
    print(_load(args.result).summary(args.result))
    return 0


def cmd_plot(args) -> int:
    from acsflow.cli import CLIError
    from acsflow.runtime.plots import plot

    if os.path.splitext(args.out)[1].lower() not in (".png", ".svg", ".pdf"):
        raise CLIError(f"--out {args.out}: FILE.png, .svg or .pdf")
    _check_out(args)
    result = _load(args.result)
    try:
        plot(result, args.signals, args.scenario, out=args.out, time=args.time)
    except OSError as exc:
        raise CLIError(f"--out {args.out}: cannot write it "
                       f"({exc.strerror or type(exc).__name__})") from None
    except ValueError as exc:
        raise CLIError(f"{args.result}: {exc}") from None
    print(f"wrote {args.out}")
    return 0


def cmd_export(args) -> int:
    from acsflow.cli import CLIError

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


def add_parsers(sub) -> None:
    p = sub.add_parser("info", help="a result file's signals, units, shapes, scenarios and "
                                    "manifest")
    p.add_argument("result", help="FILE.npz written by `acsflow run --out`")
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("plot", help="plot signals of a result file")
    p.add_argument("result", help="FILE.npz written by `acsflow run --out`")
    p.add_argument("signals", nargs="+", metavar="SIGNAL", help="block.port, or a glob")
    p.add_argument("--scenario", action="append", metavar="B|KEY=VALUE",
                   help="only these scenarios (an index, or a swept value); repeatable")
    p.add_argument("--time", choices=("s", "min", "h"),
                   help="time axis unit (default: by the run's length)")
    p.add_argument("--out", default="plot.png", help="FILE.png, .svg or .pdf")
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("export", help="a result file as CSV or NetCDF (xarray)")
    p.add_argument("result", help="FILE.npz written by `acsflow run --out`")
    p.add_argument("signals", nargs="*", metavar="SIGNAL", help="only these (default: all)")
    p.add_argument("--out", required=True, help="FILE.csv or FILE.nc")
    p.set_defaults(func=cmd_export)
