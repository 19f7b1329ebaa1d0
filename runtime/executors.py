"""Executors: run sweeps (lists of scenario batches) in-process, on a process pool or on Dask.

A :class:`Batch` is a diagram file, one override dict per scenario, a duration and a
backend. ``executor.run(batches, chunk=N)`` splits each batch into chunks of ``N``
scenarios, runs the chunks (each one ordinary batched run, compiled where the diagram
compiles, else interpreted) and concatenates them along the batch axis in the original
order, one :class:`~acsflow.runtime.results.Results` per batch.

Scenarios are independent and each has its own seed (its ``seed`` override, or the
diagram's) and its own noise generators (runtime/noise.py), so the results are the same
bit for bit whichever executor runs them and however the batch is cut:

* :class:`BatchedExecutor` (default): in this process; by default one chunk per batch,
  i.e. all scenarios of a sweep in one batched run;
* :class:`ProcessExecutor`: a local ``concurrent.futures.ProcessPoolExecutor`` ("spawn"),
  ``workers`` processes, one numba thread each;
* :class:`DaskExecutor`: a Dask distributed cluster at ``address="tcp://HOST:PORT"``, or a
  ``LocalCluster(n_workers, threads_per_worker=1, dashboard_address=None)`` that the
  executor starts and closes. A remote cluster's workers need acsflow installed and the
  diagram files at the same paths (a shared file system).

Workers load the compiled loop from the cache (``$ACSFLOW_CACHE``, passed on to local
workers, or ``~/.cache/acsflow``): only the first process to meet a structure compiles it.
A run that stops on a NaN/inf (``on_nonfinite="stop"``) raises NonFiniteError with the
results cut where the batched run would cut them (the earliest failure over all chunks).
"""

from __future__ import annotations

import math
import os
import re
import socket
import time as _time
from dataclasses import dataclass, field

import numpy as np

from acsflow.runtime.results import Results
from acsflow.runtime.scheduler import NonFiniteError, RunOptions
from acsflow.runtime.simulator import Batch  # noqa: F401 - part of this module's API

EXECUTORS = ("batched", "processes", "dask")


@dataclass
class ChunkResult:
    """What a worker sends back (plain data: picklable for processes and Dask)."""

    results: Results
    error: str | None = None  # a NonFiniteError's message
    info: dict = field(default_factory=dict)


def run_chunk(diagram: str, scenarios: list, duration, backend: str, on_nonfinite: str,
              registry: str, cache: str | None = None, threads: int | None = None
              ) -> ChunkResult:
    """Run one chunk of scenarios (in whatever process calls it) as one batched run."""
    if cache:
        os.environ["ACSFLOW_CACHE"] = cache  # compiled.cache_dir() reads it at each call
    started = _time.perf_counter()
    from acsflow.runtime.simulator import Simulator, Source

    if threads and backend == "compiled":
        try:
            import numba

            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        except ImportError:
            pass
    sim = Simulator(Source(diagram, registry, scenarios, duration), backend,
                    RunOptions(on_nonfinite=on_nonfinite))
    error = None
    try:
        results = sim.run()
    except NonFiniteError as exc:
        results, error = exc.results, str(exc)
    info = {"scenarios": len(scenarios), "worker": f"{socket.gethostname()}:{os.getpid()}",
            "wall_time_s": _time.perf_counter() - started, "backend": results.meta["backend"]}
    for key in ("compile_time_s", "compile_cached"):
        if key in results.meta:
            info[key] = results.meta[key]
    return ChunkResult(results, error, info)


class Executor:
    """Runs chunks of scenarios; subclasses provide :meth:`_map` (order-preserving)."""

    kind = "?"
    workers = 1

    def run(self, batches, chunk: int | None = None) -> list[Results]:
        """One Results per batch, scenarios in their original order."""
        started = _time.perf_counter()
        batches = [b if isinstance(b, Batch) else Batch(**b) for b in batches]
        tasks, where = [], []
        for i, b in enumerate(batches):
            size = max(1, int(chunk or self.default_chunk(len(b.scenarios))))
            for lo in range(0, len(b.scenarios), size):
                part = b.scenarios[lo:lo + size]
                tasks.append((b.diagram, list(part), b.duration, b.backend, b.on_nonfinite,
                              b.registry))
                where.append((i, lo))
        done = self._map(tasks)
        out = []
        for i in range(len(batches)):
            parts = [(lo, r) for (j, lo), r in zip(where, done, strict=True) if j == i]
            out.append(self._combine(parts, _time.perf_counter() - started))
        return out

    def default_chunk(self, n: int) -> int:
        return max(1, math.ceil(n / max(self.workers, 1)))

    def _map(self, tasks: list[tuple]) -> list[ChunkResult]:
        raise NotImplementedError

    def _combine(self, parts, wall: float) -> Results:
        combined, error = combine([r for _, r in parts], [lo for lo, _ in parts])
        combined.meta["wall_time_s"] = wall
        combined.meta["executor"] = {"kind": self.kind, "workers": self.workers,
                                     "chunks": [dict(r.info, first=lo) for lo, r in parts]}
        if error:
            combined.meta["error"] = error
            raise NonFiniteError(error, combined)
        return combined

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class BatchedExecutor(Executor):
    """In this process, chunk after chunk (by default a whole batch in one run)."""

    kind = "batched"

    def default_chunk(self, n: int) -> int:
        return max(n, 1)

    def _map(self, tasks):
        return [run_chunk(*t) for t in tasks]


class ProcessExecutor(Executor):
    """A local pool of ``workers`` spawned processes (one numba thread each by default)."""

    kind = "processes"

    def __init__(self, workers: int | None = None, threads: int = 1):
        self.workers = workers or os.cpu_count() or 1
        self.threads = threads
        self._pool = None

    def _map(self, tasks):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        if self._pool is None:
            self._pool = ProcessPoolExecutor(self.workers,
                                             mp_context=multiprocessing.get_context("spawn"))
        cache = os.environ.get("ACSFLOW_CACHE")
        futures = [self._pool.submit(run_chunk, *t, cache, self.threads) for t in tasks]
        try:
            return [f.result() for f in futures]
        except BaseException:
            for f in futures:
                f.cancel()
            self._kill()
            raise

    def _kill(self) -> None:
        """Stop the pool's worker processes now (Ctrl-C, SIGTERM, a failed chunk)."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        for p in list(getattr(pool, "_processes", {}).values()):
            if p.is_alive():
                p.terminate()
        pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class DaskExecutor(Executor):
    """Dask distributed: the scheduler at ``address``, or a LocalCluster started here."""

    kind = "dask"

    def __init__(self, address: str | None = None, workers: int = 2, threads: int = 1):
        from distributed import Client, LocalCluster

        started = _time.perf_counter()
        self.address, self.threads = address, threads
        self.cluster = None
        if address:
            self.client = Client(address)
        else:
            import logging

            # CRITICAL: a worker's heartbeat meeting the closed scheduler at the end of a
            # run logs a traceback at ERROR; a failed task raises in the caller anyway
            self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                        dashboard_address=None, processes=True,
                                        silence_logs=logging.CRITICAL)
            self.client = Client(self.cluster)
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})) or workers)
        self.start_time_s = _time.perf_counter() - started

    def _map(self, tasks):
        # local workers get this process's cache folder; remote ones keep their own
        cache = None if self.address else os.environ.get("ACSFLOW_CACHE")
        futures = [self.client.submit(run_chunk, *t, cache, self.threads, pure=False)
                   for t in tasks]
        try:
            return self.client.gather(futures)
        except BaseException:
            self.client.cancel(futures)
            raise

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def make_executor(kind: str = "batched", address: str | None = None,
                  workers: int | None = None) -> Executor:
    """An executor by name: ``batched``, ``processes`` or ``dask`` (``address`` optional)."""
    if kind == "batched":
        return BatchedExecutor()
    if kind == "processes":
        return ProcessExecutor(workers)
    if kind == "dask":
        return DaskExecutor(address, workers or 2)
    raise ValueError(f"unknown executor {kind!r} (choose from {', '.join(EXECUTORS)})")


# ----- putting chunks back together -----------------------------------------------------
_SCENARIO = re.compile(r"scenario (\d+)")


def _shift(message: str, offset: int) -> str:
    return _SCENARIO.sub(lambda m: f"scenario {int(m.group(1)) + offset}", message)


def combine(chunks: list[ChunkResult], offsets: list[int]) -> tuple[Results, str | None]:
    """Concatenate chunk results along the batch axis; (results, NonFinite message or None).

    When a chunk stopped on a NaN/inf, every chunk is cut to the row the batched run would
    have stopped at: the earliest failure (ties: the first scenario's chunk)."""
    errors = [(len(c.results.time), k) for k, c in enumerate(chunks) if c.error]
    rows = min(len(c.results.time) for c in chunks)
    error = None
    if errors:
        rows, k = min(errors)
        error = _shift(chunks[k].error, offsets[k])
    first = chunks[0].results
    signals = {key: np.concatenate([c.results.signals[key][:rows] for c in chunks], axis=1)
               for key in first.signals}
    meta = dict(first.meta)
    meta["seeds"] = [s for c in chunks for s in c.results.meta.get("seeds", [])]
    meta["batch"] = len(meta["seeds"])  # one seed per scenario
    meta["failed_scenarios"] = [b + lo for c, lo in zip(chunks, offsets, strict=True)
                                for b in c.results.meta.get("failed_scenarios", [])]
    failures = [_shift(m, lo) for c, lo in zip(chunks, offsets, strict=True)
                for m in c.results.meta.get("failures", [])]
    if failures:
        meta["failures"] = failures
    backends = sorted({c.results.meta.get("backend") for c in chunks})
    meta["backend"] = backends[0] if len(backends) == 1 else "+".join(backends)
    if any(c.results.meta.get("interrupted") for c in chunks):
        meta["interrupted"] = True
    times = [c.results.meta["compile_time_s"] for c in chunks if "compile_time_s" in c.results.meta]
    if times:
        meta["compile_time_s"] = max(times)
        meta["compile_cached"] = all(c.results.meta.get("compile_cached") for c in chunks
                                     if "compile_time_s" in c.results.meta)
    for key in ("error", "interrupted_at_s"):
        meta.pop(key, None)
    return Results(first.time[:rows], signals, dict(first.units), meta), error
