"""The executor options of the commands that run sweeps (``acsflow run``, ``fdi campaign``,
``fdi case``): ``--executor``, ``--dask``, ``--workers``, and the executor they name."""

from __future__ import annotations

from acsflow.errors import CLIError


def executor_of(args):
    """The executor of ``--executor``/``--dask``/``--workers`` (runtime/executors.py);
    a missing package is one line."""
    from acsflow.runtime.executors import make_executor

    kind = "dask" if getattr(args, "dask", None) else args.executor
    try:
        return make_executor(kind, args.dask, args.workers)
    except ImportError as exc:
        raise CLIError(f"--executor {kind}: {exc}") from None


def executor_options(p) -> None:
    """``--executor``, ``--dask``, ``--workers`` (acsflow run and the FDI studies)."""
    p.add_argument("--executor", choices=("batched", "processes", "dask"), default="batched",
                   help="run the scenarios in this process (one batched run, default), on a "
                        "local process pool, or on Dask (runtime/executors.py)")
    p.add_argument("--dask", metavar="tcp://HOST:PORT",
                   help="the Dask scheduler (default: a local cluster started for the run)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes (default: the cores) or local Dask workers (2)")


def on_executor(command):
    """``command(args)`` with every sweep it runs on ``--executor``/``--dask`` (one
    executor for the whole command: runtime/simulator.py ``executing``)."""
    def run(args) -> int:
        from acsflow.runtime.simulator import executing

        if args.workers is not None and args.workers < 1:
            raise CLIError("--workers must be >= 1")
        if args.executor == "batched" and not args.dask:
            return command(args)
        with executor_of(args) as executor, executing(executor):
            return command(args)

    return run
