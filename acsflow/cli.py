"""The ``acsflow`` command line.

Commands: run, demo, check, blocks, graph, info, plot, export, step-info, rerun, view,
linearize, design-pid, fdi.

Every error is one line on stderr and exit code 2; set ACSFLOW_DEBUG=1 for a traceback.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from dataclasses import replace

from acsflow.errors import EXIT_USAGE, CLIError
from acsflow.executor_options import executor_of, executor_options


def sweep(args) -> tuple[list[dict], list[str]]:
    """The per-scenario overrides (``--set``, ``--batch`` zipped, ``--grid`` crossed;
    acsflow/sweeps.py) and the swept keys."""
    from acsflow.sweeps import SweepError, parse_lists, parse_sets, scenarios

    try:
        batch = parse_lists(args.batch, "--batch")
        grid = parse_lists(getattr(args, "grid", None), "--grid")
        return scenarios(parse_sets(args.set), batch, grid), [*batch, *grid]
    except SweepError as exc:
        raise CLIError(str(exc)) from None


def scenarios_from(args) -> list[dict]:
    return sweep(args)[0]


def registry(args=None):
    """Every block the CLI knows (acsflow/registry.py), with the ``--blocks`` modules."""
    from acsflow.registry import BlockModuleError, with_blocks

    try:
        return with_blocks(getattr(args, "blocks", None) or ())
    except BlockModuleError as exc:
        raise CLIError(f"--blocks {exc}") from None


def source_of(args):
    """What ``args`` loads (runtime/simulator.py Source): the diagram, the registry with
    ``--blocks``, the scenarios, ``--duration``, ``--allow-imports``, ``--log``."""
    from acsflow.runtime.simulator import Source

    return Source(args.diagram, registry(args), tuple(scenarios_from(args)),
                  getattr(args, "duration", None), bool(getattr(args, "allow_imports", False)),
                  tuple(getattr(args, "log", None) or ()))


def run_hooks():
    """What the registry adds around a run (acsflow/registry.py HOOKS: the FDI checks,
    recording and declarations); the core command knows no signal names."""
    from acsflow.registry import HOOKS

    return HOOKS


def load_plan(args):
    """Load, resolve and probe the diagram (own blocks: runtime/probe.py; the registry's
    checks: run_hooks); with several scenarios, their size is estimated from the first one
    before all are loaded."""
    from acsflow.runtime.errors import DiagramError
    from acsflow.runtime.probe import probe_plan

    if not os.path.isfile(args.diagram):
        raise CLIError(f"{args.diagram}: no such diagram file")
    src = source_of(args)
    try:
        if len(src.scenarios) > 1:
            first = src.plan(src.scenarios[:1])
            check_size(first, list(src.scenarios), sweep(args)[1], _load_s(src), args)
        plan = src.plan()
    except DiagramError as exc:
        raise attribute(exc, list(src.scenarios), args) from None
    check = run_hooks().check
    problems = (check(plan.diagram) if check else []) + probe_plan(plan)
    if problems:
        raise DiagramError(problems)
    return plan


def attribute(exc, scenarios: list[dict], args):
    """``exc`` with ``(value from --set KEY)`` told as the --batch/--grid item it came from
    when scenario ``exc.scenario`` of a sweep failed."""
    from acsflow.runtime.errors import DiagramError
    from acsflow.sweeps import item_origin

    i = getattr(exc, "scenario", None)
    if i is None or len(scenarios) < 2:
        return exc
    lists = {"--batch": getattr(args, "batch", None), "--grid": getattr(args, "grid", None)}
    return DiagramError([(w, item_origin(msg, scenarios[i], lists)) for w, msg in exc.problems])


def _load_s(src) -> float:
    """CPU seconds that loading takes per scenario (from 1 and 3 of them), for a sweep
    long enough that loading alone matters; 0 for shorter ones."""
    if len(src.scenarios) < 1000:
        return 0.0
    import time

    took = []
    for n in (1, 3):
        started = time.process_time()
        src.flat(src.scenarios[:n])
        took.append(time.process_time() - started)
    return max(took[1] - took[0], 0.0) / 2


def check_size(first, scenarios, swept, load_s: float, args) -> None:
    """Refuse a sweep whose estimated memory exceeds the machine's (runtime/sizes.py)."""
    from acsflow.runtime.sizes import refusal

    problem = refusal(first, len(scenarios), " x ".join(swept) or "the scenarios", load_s)
    if problem and not getattr(args, "yes", False):
        raise CLIError(problem + "; give fewer values (or --yes to try anyway)")


# ----- commands -----
def cmd_check(args) -> int:
    plan = load_plan(args)
    print(plan.describe())
    modules = [f for f in plan.diagram.files if f.endswith(".py")]
    modules += [b for b in getattr(args, "blocks", None) or [] if b not in modules]
    if modules:
        print(f"imported block modules (their code ran): {', '.join(modules)}")
    print(f"ok: {args.diagram}")
    return 0


def reads_of(plan) -> list[tuple[str, str]]:
    """(file, what it is) for every file a run of ``plan`` reads."""
    d = plan.diagram
    out = [(d.file, "the diagram file")]
    for f in d.files:
        what = ("an imported block module" if f.endswith(".py") else
                "a data file (model, curves)" if f in d.data_files else "a subsystem file")
        out.append((f, what))
    return out


def check_outputs(args) -> None:
    """Every file the run will write can be written: checked before anything is simulated
    (runtime/outputs.py), one line naming the option and the path as given."""
    from acsflow.runtime.outputs import OutputError, check_writable, refuse_inputs, same_file

    paths = (("--out", args.out), ("--rerun", args.rerun),
             ("--checkpoint", args.checkpoint),
             ("--resume", args.resume if not args.checkpoint else None))
    reads = [(args.diagram, "the diagram file")]
    if args.resume:
        reads.append((args.resume, "the checkpoint (--resume)"))
    given = []
    for option, path in paths:
        if path is not None:
            try:
                # checkpoints go on into the --resume file: only --out/--rerun are refused
                refuse_inputs(path, option, reads if option in ("--out", "--rerun")
                              else reads[:1])
                for other, before in given:
                    if same_file(path, before):
                        raise OutputError(f"{option} {path}: is also given to {other}")
                check_writable(path, option)
            except OutputError as exc:
                raise CLIError(str(exc)) from None
            given.append((option, path))


def refuse_onto_reads(args, plan) -> None:
    """No output onto a file the loaded diagram reads (subsystems, modules, models)."""
    from acsflow.runtime.outputs import OutputError, refuse_inputs

    for option, path in (("--out", args.out), ("--rerun", args.rerun),
                         ("--checkpoint", args.checkpoint)):
        try:
            refuse_inputs(path, option, reads_of(plan))
        except OutputError as exc:
            raise CLIError(str(exc)) from None


def cmd_run(args) -> int:
    from acsflow.runtime.outputs import OutputError, OutputLock

    check_outputs(args)
    if not args.out:
        return _run(args)
    try:
        lock = OutputLock(args.out).__enter__()
    except OutputError as exc:
        raise CLIError(str(exc)) from None
    try:
        return _run(args)
    finally:
        lock.__exit__(None, None, None)


def save_results(results, args, partial: str | None = None) -> tuple[str, bool]:
    """Write ``results`` to --out (removing a NAME.partial.npz it supersedes), or to
    NAME.partial.npz when ``partial`` (why the run stopped early); if that fails, to a
    fallback file. Returns (path written, fell back)."""
    from acsflow.runtime.outputs import OutputError, partial_path, save_or_fallback

    target = args.out
    if partial:
        results.meta["partial"] = partial
        target = partial_path(args.out)
    size = 8 * results.samples + sum(v.nbytes for v in results.signals.values())
    try:
        written, reason = save_or_fallback(results.save, target, size)
    except OutputError as exc:
        raise CLIError(str(exc)) from None
    if written == args.out and os.path.exists(partial_path(args.out)):
        os.unlink(partial_path(args.out))  # the finished run supersedes an interrupted one
    if reason is not None:
        print(f"acsflow: error: cannot write {target} ({reason}); the results are kept in "
              f"{written}", file=sys.stderr)
    return written, reason is not None


def _run(args) -> int:
    from acsflow.runtime.checkpoint import CheckpointError
    from acsflow.runtime.scheduler import NonFiniteError, RunOptions
    from acsflow.runtime.simulator import Simulator

    plan = load_plan(args)
    refuse_onto_reads(args, plan)
    hooks = run_hooks()
    sinks = []
    if args.rerun or args.rerun_connect:
        from acsflow.runtime.streaming import RerunSink
        from acsflow.sweeps import labels

        given = dict(path=args.rerun, url=args.rerun_connect, scenarios=labels(*sweep(args)))
        sink = hooks.sink(plan, **given) if hooks.sink else None
        sinks.append(sink if sink is not None else RerunSink.for_plan(plan, **given))
    options = RunOptions(on_nonfinite=args.on_nonfinite, progress=not args.quiet,
                         checkpoint=args.checkpoint or args.resume,
                         checkpoint_every_s=args.checkpoint_every, resume=args.resume)
    if args.checkpoint_every < 0:
        raise CLIError("--checkpoint-every must be >= 0")
    if args.dask:
        args.executor = "dask"
    if (args.chunk is not None and args.chunk < 1) or (args.workers is not None
                                                       and args.workers < 1):
        raise CLIError("--chunk and --workers must be >= 1")
    sim = Simulator(source_of(args), args.backend, options, plan=plan)
    if args.executor != "batched" or args.chunk:
        if sinks or options.checkpoint:
            raise CLIError("--rerun, --checkpoint and --resume need --executor batched "
                           "without --chunk")
        if getattr(args, "blocks", None):
            raise CLIError("--blocks needs --executor batched without --chunk (or name the "
                           "modules under imports: in the diagram file)")

        def run():
            from acsflow.registry import NAME

            on = replace(sim, source=replace(sim.source, registry=NAME))
            with executor_of(args) as executor:
                return on.batch(executor, args.chunk)
    else:
        fn, note = sim.runner()
        if note:
            print(f"acsflow: {note}", file=sys.stderr)

        def run():
            return sim.run(sinks, fn)
    try:
        results = run()
    except CheckpointError as exc:
        raise CLIError(str(exc)) from None
    except KeyboardInterrupt:  # before the run loop took over: still close the recording
        for sink in sinks:
            sink.close(None)
        if args.rerun and not _recording_failed(sinks, args):
            print(f"partial recording written to {args.rerun}", file=sys.stderr)
        raise
    except NonFiniteError as exc:
        from acsflow.runtime.driver import KernelError

        _attach_manifest(exc.results, sim, args)
        for sink in sinks:  # the scheduler stopped before closing them: keep the recording
            sink.close(exc.results)
        if args.rerun and not _recording_failed(sinks, args):
            print(f"partial recording up to the failure written to {args.rerun}",
                  file=sys.stderr)
        if args.out:
            kind = "kernel error" if isinstance(exc, KernelError) else "non-finite"
            written, _ = save_results(exc.results, args, kind)
            print(f"partial results up to the failure written to {written}", file=sys.stderr)
        raise CLIError(str(exc)) from None
    _attach_manifest(results, sim, args)
    if hooks.after:
        hooks.after(results)
    meta = results.meta
    written, fell_back = None, False
    if args.out:
        written, fell_back = save_results(results, args,
                                          "interrupted" if meta.get("interrupted") else None)
    lost = _recording_failed(sinks, args) + _checkpoint_failed(meta, args)
    status = "interrupted" if meta.get("interrupted") else "done"
    print(f"{status}: {plan.diagram.name}, {results.samples} samples x {plan.batch} "
          f"scenario(s), {meta['wall_time_s']:.2f} s wall ({meta.get('engine', meta['backend'])}"
          + (f", compile {meta['compile_time_s']:.2f} s" if "compile_time_s" in meta else "")
          + (f" ({meta['build_wait_s']:.1f} s of it waiting for another process's build)"
             if meta.get("build_wait_s", 0) > 0.05 else "")
          + (f", structure {meta['plan_key']}" if "plan_key" in meta else "")
          + (f", {meta['executor']['kind']}: {len(meta['executor']['chunks'])} chunk(s) on "
             f"{meta['executor']['workers']} worker(s)" if "executor" in meta else "")
          + ")"
          + (f" -> {written}" + (" (partial)" if meta.get("interrupted") else "")
             if written else "")
          + (f", {args.rerun}" + (" (partial recording)" if meta.get("interrupted") else "")
             if args.rerun and not any(getattr(k, "failed", None) for k in sinks) else ""))
    for failure in meta.get("failures", []):
        print(f"scenario failed: {failure}", file=sys.stderr)
    if not (args.out or args.rerun or args.rerun_connect):
        print("acsflow: warning: the results were not kept (give --out FILE.npz or "
              "--rerun FILE.rrd)", file=sys.stderr)
    _checkpoint_note(meta, args, options.checkpoint)
    return 130 if meta.get("interrupted") else EXIT_USAGE if fell_back or lost else 0


def _recording_failed(sinks, args) -> int:
    """Say (one line) that the recording could not be written (a full disk); 1 if so."""
    for sink in sinks:
        if getattr(sink, "failed", None):
            print(f"acsflow: error: cannot write --rerun {args.rerun} ({sink.failed}); no "
                  "recording was kept (nothing was left under that name)", file=sys.stderr)
            return 1
    return 0


def _checkpoint_failed(meta, args) -> int:
    reason = meta.get("checkpoint_failed")
    if reason:
        print(f"acsflow: error: cannot write --checkpoint {args.checkpoint or args.resume} "
              f"({reason}); the run went on without checkpoints", file=sys.stderr)
    return int(bool(reason))


def _checkpoint_note(meta, args, path) -> None:
    """After an interruption: where the checkpoint is and how to go on. After a finished
    run whose results are written: remove the checkpoint (nothing is left to resume)."""
    if not path:
        return
    if meta.get("interrupted"):
        where = meta.get("checkpoint")
        if where:
            print(f"checkpoint at t = {where['time_s']:g} s written to {path}; continue with "
                  f"the same command and --resume {path}", file=sys.stderr)
        else:
            print("no checkpoint written (interrupted before the first step)",
                  file=sys.stderr)
    elif args.out and os.path.exists(path):
        os.unlink(path)


def _attach_manifest(results, sim, args) -> None:
    """What produced these results (runtime/manifest.py), in ``meta['manifest']``."""
    from acsflow.sweeps import as_batch_entries, labels

    scenarios, swept = sweep(args)  # a grid is stored as the --batch lists it expands to
    results.meta["scenarios"] = labels(scenarios, swept)
    results.meta["manifest"] = sim.manifest(
        argv=getattr(args, "argv", []), sets=args.set or [],
        batch=as_batch_entries(scenarios, swept), duration=args.duration,
        blocks=getattr(args, "blocks", None))


def cmd_rerun(args) -> int:
    """Run again from a result file's manifest; exit 0 if bit-identical, 1 if not."""
    from acsflow.runtime.manifest import compare_results, run_argv
    from acsflow.runtime.results import Results, npz_problem

    if not os.path.isfile(args.result):
        raise CLIError(f"{args.result}: no such result file")
    problem = npz_problem(args.result)
    if problem:
        raise CLIError(f"{args.result}: not a result file ({problem})")
    try:
        old = Results.load(args.result)
    except Exception as exc:  # noqa: BLE001 - any unreadable file: one line
        raise CLIError(f"{args.result}: not a result file ({' '.join(str(exc).split())})") from None
    from acsflow.runtime.outputs import is_partial_name

    if old.meta.get("partial") or old.meta.get("interrupted") or is_partial_name(args.result):
        at = old.meta.get("interrupted_at_s")
        raise CLIError(f"{args.result}: partial results (the run stopped early"
                       + (f" at t = {at:g} s" if at is not None else "")
                       + "): nothing complete to compare; run its command again to finish it")
    manifest = old.meta.get("manifest")
    if not isinstance(manifest, dict):
        raise CLIError(f"{args.result}: has no manifest (written before acsflow stored one)")
    out = args.out
    if out is None:
        import tempfile

        fd, out = tempfile.mkstemp(prefix=".rerun-", suffix=".npz")
        os.close(fd)
    try:
        try:
            argv, note = run_argv(manifest, out)
        except ValueError as exc:
            raise CLIError(f"{args.result}: {exc}") from None
        if note:
            print(f"acsflow: note: {note}", file=sys.stderr)
        run_args = build_parser().parse_args(argv)
        run_args.argv = argv
        code = run_args.func(run_args)
        if code != 0:
            return code
        diff = compare_results(old, Results.load(out))
    finally:
        if args.out is None and os.path.exists(out):
            os.unlink(out)
    if diff:
        print(f"different: {diff}")
        return 1
    print(f"identical: {len(old.signals)} signals x {len(old.time)} samples are bit-identical "
          f"to {args.result}")
    return 0


def cmd_view(args) -> int:
    from acsflow.runtime.viewer import ViewerError, serve

    try:
        return serve(args.file, web_port=args.web_port, grpc_port=args.grpc_port,
                     timeout_s=args.timeout_s)
    except ViewerError as exc:
        raise CLIError(str(exc)) from None


def cmd_blocks(args) -> int:
    from acsflow.runtime.describe import describe_block

    reg = registry(args)
    names = [args.name] if args.name else sorted(reg)
    for name in names:
        if name not in reg:
            from acsflow.runtime.params import suggest

            raise CLIError(f"unknown block type {name!r}{suggest(name, reg)}")
        print(describe_block(name, reg[name], full=bool(args.name)))
    return 0


def cmd_graph(args) -> int:
    from acsflow.runtime.outputs import OutputError, check_writable, refuse_inputs
    from acsflow.runtime.picture import draw

    plan = load_plan(args)
    try:
        refuse_inputs(args.out, "--out", reads_of(plan))
        check_writable(args.out, "--out")
    except OutputError as exc:
        raise CLIError(str(exc)) from None
    wires = draw(plan, args.out, expand=args.expand)
    print(f"wrote {args.out} ({len(wires)} wires)")
    return 0


def build_parser(fdi: bool = True) -> argparse.ArgumentParser:
    """The whole command line; without ``fdi``, no ``acsflow fdi`` commands (their imports
    and parsers cost a run 0.1 s: :func:`main` leaves them out when another command runs)."""
    parser = argparse.ArgumentParser(prog="acsflow", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    def diagram_args(p):
        p.add_argument("diagram", help="diagram file (diagrams/*.yaml)")
        p.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="override a parameter: name, sub.name, path/block.param, simulation.dt")
        p.add_argument("--batch", action="append", metavar="KEY=V1,V2,...",
                       help="one scenario per value (several --batch lists are zipped)")
        p.add_argument("--grid", action="append", metavar="KEY=V1,V2,...",
                       help="sweep: every combination of the --grid lists (times --batch)")
        p.add_argument("--blocks", action="append", metavar="MODULE",
                       help="block modules of one's own: FILE.py or a module name with a "
                            "BLOCKS tuple")
        p.add_argument("--allow-imports", action="store_true",
                       help="let the diagram's imports: name modules outside its folder "
                            "(importing runs their code)")
        p.add_argument("--yes", action="store_true",
                       help="run a sweep even when its estimated memory exceeds the machine's")

    p = sub.add_parser("run", help="simulate a diagram")
    diagram_args(p)
    p.add_argument("--duration", type=float, help="override simulation.duration (s)")
    p.add_argument("--out", help="write the logged signals to FILE.npz")
    p.add_argument("--log", action="append", metavar="SIGNAL",
                   help="log this signal too (block.port, a subsystem's outport, or a glob "
                        "such as 'wheel.*'; repeatable)")
    p.add_argument("--rerun", metavar="FILE.rrd", help="stream the logged signals to a recording")
    p.add_argument("--rerun-connect", metavar="URL",
                   help="stream to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy")
    p.add_argument("--on-nonfinite", choices=("stop", "mark"), default="stop",
                   help="stop at a NaN/inf, or mark that scenario failed and go on")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--backend", choices=("auto", "compiled", "composed", "interpreted"),
                   default="auto",
                   help="auto (default: picks by expected work and says why), the fused numba "
                        "loop (where every block compiles), the composed build (one compiled "
                        "function set per subsystem structure: quicker to build, slower to "
                        "run) or the interpreted reference scheduler")
    p.add_argument("--checkpoint", metavar="FILE.ckpt",
                   help="write a checkpoint periodically and on Ctrl-C/SIGTERM/errors")
    p.add_argument("--checkpoint-every", type=float, default=30.0, metavar="S",
                   help="seconds of wall time between checkpoints (30)")
    p.add_argument("--resume", metavar="FILE.ckpt",
                   help="continue an interrupted run from its checkpoint (same diagram, "
                        "overrides and backend); checkpoints go on into the same file "
                        "unless --checkpoint names another")
    executor_options(p)
    p.add_argument("--chunk", type=int, metavar="N",
                   help="scenarios per chunk (default: all in one run when batched, else "
                        "an even share per worker)")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("demo", help="the main job: fault pattern F1 on the yaw wheel, three "
                                    "observers, declared faults, a recording and a figure")
    p.add_argument("--out", default="out/demo", help="output folder")
    p.add_argument("--duration-min", type=float, default=3000.0,
                   help="simulated minutes of the pattern (3000: all of it)")
    p.set_defaults(func=lambda a: __import__("acsflow.demo", fromlist=["main"]).main(
        a.out, a.duration_min))

    p = sub.add_parser("check", help="validate a diagram; print its execution order and rates")
    diagram_args(p)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("blocks", help="list block types with ports, parameters and units")
    p.add_argument("name", nargs="?", help="one block type: its whole page")
    p.add_argument("--blocks", action="append", metavar="MODULE",
                   help="block modules of one's own: FILE.py or a module name")
    p.set_defaults(func=cmd_blocks)

    p = sub.add_parser("graph", help="draw the resolved diagram (PNG or SVG)")
    diagram_args(p)
    p.add_argument("--out", default="diagram.png", help="FILE.png or FILE.svg")
    p.add_argument("--expand", action="store_true",
                   help="draw each subsystem as a cluster of its blocks (one level)")
    p.set_defaults(func=cmd_graph)

    p = sub.add_parser("rerun", help="run again from a result file's manifest; "
                                     "exit 0 if the results are bit-identical")
    p.add_argument("result", help="a result file written by `acsflow run --out`")
    p.add_argument("--out", help="keep the new results in FILE.npz")
    p.set_defaults(func=cmd_rerun)

    p = sub.add_parser("view", help="serve the Rerun web viewer on 127.0.0.1 until Ctrl-C")
    p.add_argument("file", nargs="?", help="a recording (FILE.rrd) to open")
    p.add_argument("--web-port", type=int, default=9090, help="web viewer port (9090)")
    p.add_argument("--grpc-port", type=int, default=9876,
                   help="port that `acsflow run --rerun-connect` streams to (9876)")
    p.add_argument("--timeout-s", type=float, help="stop after this many seconds (tests)")
    p.set_defaults(func=cmd_view)

    from acsflow.results_cli import add_parsers as add_result_commands

    add_result_commands(sub)
    from acsflow.design_pid import add_parser as add_design_pid

    add_design_pid(sub)
    from acsflow.linearize_cli import add_parser as add_linearize

    add_linearize(sub, load_plan)
    if fdi:
        from acsflow.fdi_commands.main import add_fdi_commands

        add_fdi_commands(sub)
    return parser


def _other_command(argv: list[str]) -> bool:
    """Does ``argv`` name a command other than ``fdi`` first (so the parser needs no FDI
    commands)? Help or an unknown word builds them all."""
    return bool(argv) and argv[0] in COMMANDS


COMMANDS = ("run", "demo", "check", "blocks", "graph", "rerun", "view")
"""Commands of this module's parser that never need the FDI commands' parsers."""


def _sigterm(signum, frame):
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    from acsflow.runtime.errors import DiagramError
    from acsflow.runtime.params import ParamError

    parser = build_parser(fdi=not _other_command(sys.argv[1:] if argv is None else argv))
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # for the run manifest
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
    except BrokenPipeError:  # `acsflow blocks | head`: the reader left; nothing to report
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):  # stdout without a file descriptor (captured)
            pass
        return 0
    except Exception as exc:  # noqa: BLE001 - the CLI promises one line, never a traceback
        if os.environ.get("ACSFLOW_DEBUG"):
            raise
        message = " ".join(str(exc).split()) or type(exc).__name__
        print(f"acsflow: error: {type(exc).__name__}: {message}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
