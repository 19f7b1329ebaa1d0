"""The ``acsflow`` command line: run, check, blocks, graph, design-pid (and fdi, later).

Every error is one line on stderr and exit code 2; set ACSFLOW_DEBUG=1 for a traceback.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys

import yaml

EXIT_USAGE = 2


class CLIError(Exception):
    """A user-facing error: printed as one line, exit code 2."""


def parse_assignments(items: list[str], option: str) -> dict:
    """``key=value`` pairs; values are parsed as YAML scalars/lists (never as code)."""
    from acsflow.runtime.yamlfile import load_value

    out = {}
    for item in items or []:
        key, eq, text = item.partition("=")
        if not eq or not key:
            raise CLIError(f"{option} {item!r}: expected key=value")
        try:
            out[key.strip()] = load_value(text)
        except yaml.YAMLError:
            raise CLIError(f"{option} {item!r}: cannot read the value") from None
    return out


def scenarios_from(args) -> list[dict]:
    """The per-scenario overrides from ``--set`` (all) and ``--batch key=v1,v2,...``."""
    common = parse_assignments(args.set, "--set")
    batch = {}
    for item in args.batch or []:
        key, eq, text = item.partition("=")
        if not eq:
            raise CLIError(f"--batch {item!r}: expected key=v1,v2,...")
        values = [parse_assignments([f"x={v}"], "--batch")["x"] for v in text.split(",")]
        batch[key.strip()] = values
    sizes = {len(v) for v in batch.values()}
    if len(sizes) > 1:
        raise CLIError("--batch lists must all have the same length")
    n = sizes.pop() if sizes else 1
    return [dict(common, **{k: v[b] for k, v in batch.items()}) for b in range(n)]


def registry():
    from acsflow.fdi.registry import REGISTRY

    return REGISTRY


def load_plan(args):
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram

    if not os.path.isfile(args.diagram):
        raise CLIError(f"{args.diagram}: no such diagram file")
    diagram = load_diagram(args.diagram, registry(), scenarios_from(args),
                           getattr(args, "duration", None))
    return resolve(diagram)


# ----- commands -----
def cmd_check(args) -> int:
    plan = load_plan(args)
    print(plan.describe())
    print(f"ok: {args.diagram}")
    return 0


def cmd_run(args) -> int:
    import numpy as np

    from acsflow.runtime.scheduler import NonFiniteError, RunOptions, simulate

    plan = load_plan(args)
    sinks = []
    if args.rerun or args.rerun_connect:
        from acsflow.runtime.streaming import RerunSink

        sinks.append(RerunSink(plan.diagram.name, path=args.rerun, url=args.rerun_connect))
    options = RunOptions(on_nonfinite=args.on_nonfinite, progress=not args.quiet)
    run = simulate
    if args.backend == "compiled":
        from acsflow.runtime.compiled import compiled_support, simulate_compiled

        blockers = compiled_support(plan)
        if blockers:
            print("acsflow: using the interpreted backend; not compilable: "
                  + ", ".join(blockers), file=sys.stderr)
        else:
            run = simulate_compiled
    try:
        # NaN/inf are reported by the scheduler (block, port, scenario, time) in one line;
        # numpy's own floating-point warnings would only add lines to stderr.
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            results = run(plan, sinks, options)
    except NonFiniteError as exc:
        if args.out:
            exc.results.save(args.out)
            print(f"partial results up to the failure written to {args.out}", file=sys.stderr)
        raise CLIError(str(exc)) from None
    if args.out:
        results.save(args.out)
    meta = results.meta
    status = "interrupted" if meta.get("interrupted") else "done"
    print(f"{status}: {plan.diagram.name}, {len(results.time)} samples x {plan.batch} "
          f"scenario(s), {meta['wall_time_s']:.2f} s wall ({meta['backend']}"
          + (f", compile {meta['compile_time_s']:.2f} s" if "compile_time_s" in meta else "")
          + ")"
          + (f" -> {args.out}" if args.out else "") + (f", {args.rerun}" if args.rerun else ""))
    for failure in meta.get("failures", []):
        print(f"scenario failed: {failure}", file=sys.stderr)
    return 130 if meta.get("interrupted") else 0


def cmd_blocks(args) -> int:
    from acsflow.runtime.describe import describe_block

    reg = registry()
    names = [args.name] if args.name else sorted(reg)
    for name in names:
        if name not in reg:
            from acsflow.runtime.params import suggest

            raise CLIError(f"unknown block type {name!r}{suggest(name, reg)}")
        print(describe_block(name, reg[name]))
    return 0


def cmd_graph(args) -> int:
    from acsflow.runtime.picture import draw

    plan = load_plan(args)
    draw(plan, args.out)
    print(f"wrote {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="acsflow", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    def diagram_args(p):
        p.add_argument("diagram", help="diagram file (diagrams/*.yaml)")
        p.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="override a parameter: name, sub.name, path/block.param, simulation.dt")
        p.add_argument("--batch", action="append", metavar="KEY=V1,V2,...",
                       help="one scenario per value (several --batch lists are zipped)")

    p = sub.add_parser("run", help="simulate a diagram")
    diagram_args(p)
    p.add_argument("--duration", type=float, help="override simulation.duration (s)")
    p.add_argument("--out", help="write the logged signals to FILE.npz")
    p.add_argument("--rerun", metavar="FILE.rrd", help="stream the logged signals to a recording")
    p.add_argument("--rerun-connect", metavar="URL",
                   help="stream to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy")
    p.add_argument("--on-nonfinite", choices=("stop", "mark"), default="stop",
                   help="stop at a NaN/inf, or mark that scenario failed and go on")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--backend", choices=("compiled", "interpreted"), default="compiled",
                   help="fused numba loop (default, where every block compiles) or the "
                        "interpreted reference scheduler")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("check", help="validate a diagram; print its execution order and rates")
    diagram_args(p)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("blocks", help="list block types with ports, parameters and units")
    p.add_argument("name", nargs="?", help="one block type")
    p.set_defaults(func=cmd_blocks)

    p = sub.add_parser("graph", help="draw the resolved diagram (PNG or SVG)")
    diagram_args(p)
    p.add_argument("--out", default="diagram.png", help="FILE.png or FILE.svg")
    p.set_defaults(func=cmd_graph)

    from acsflow.design_pid import add_parser as add_design_pid

    add_design_pid(sub)
    return parser


def _sigterm(signum, frame):
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    from acsflow.runtime.errors import DiagramError
    from acsflow.runtime.params import ParamError

    parser = build_parser()
    args = parser.parse_args(argv)
    signal.signal(signal.SIGTERM, _sigterm)
    try:
        return args.func(args)
    except (CLIError, DiagramError, ParamError) as exc:
        for line in str(exc).splitlines() or [type(exc).__name__]:
            print(f"acsflow: error: {line}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("acsflow: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - the CLI promises one line, never a traceback
        if os.environ.get("ACSFLOW_DEBUG"):
            raise
        message = " ".join(str(exc).split()) or type(exc).__name__
        print(f"acsflow: error: {type(exc).__name__}: {message}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
