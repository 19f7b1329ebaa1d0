"""The compiled backend: a Plan's whole time loop as one generated function, in chunks.

* :mod:`acsflow.runtime.codegen` writes ``run(b0, b1, k0, k1, ...)``: ticks ``[k0, k1)`` of
  scenarios ``[b0, b1)`` with the interpreted scheduler's exact semantics, every signal a
  local float (or a small buffer for a vector port) and every state a small local array,
  calling each block's own kernels (the block math exists once).
* :mod:`acsflow.runtime.build` turns it into an *entry*: the numba build (cached on disk,
  or compiled here), or the same source run by Python, which needs no compile. The
  ``tier`` of :func:`simulate_compiled` picks: ``"compiled"`` waits for the numba build,
  ``"python"`` never compiles, ``"tiered"`` steps with Python at once while a background
  process compiles, and switches to the numba build at the first chunk boundary after it
  is ready (same arguments, same state layout, same results bit for bit).
* Python drives the entry in chunks (~0.5 s of work): before each chunk it pre-draws every
  random node's noise, (B, hits, size), from the same :class:`NoiseStream` generators as
  the interpreter; after it, it reports non-finite outputs found at log ticks through the
  interpreter's own ``_check`` (stop or mark), flushes sinks, moves the progress bar and
  lets Ctrl-C through. States and held outputs are carried between chunks in (B, ...)
  arrays. The numba build releases the GIL: a batch is split over numba's thread count.
"""

from __future__ import annotations

import sys
import time as _time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from acsflow.runtime import build, checkpoint, codegen
from acsflow.runtime.build import c_array as _c
from acsflow.runtime.build import compiled_support  # noqa: F401 - the backend's API
from acsflow.runtime.graph import Plan
from acsflow.runtime.jitops import register_ops  # noqa: F401 - the backend's API
from acsflow.runtime.noise import NoiseStream
from acsflow.runtime.results import Results
from acsflow.runtime.scheduler import (
    RunOptions,
    _check,
    _flush,
    _meta,
    _progress,
    _Run,
    _truncate,
)

CHUNK_SECONDS = 0.5
"""Target wall time of one chunk between returns to Python."""
TIERS = ("compiled", "python", "tiered")


def _draw(stream: NoiseStream, hits: int) -> np.ndarray:
    """The next ``hits`` noise rows of every scenario, (B, hits, size): a generator's stream is
    the same however it is cut, so these are the rows NoiseStream.draw() would give in turn."""
    return np.stack([g.standard_normal(hits * stream.size).reshape(hits, stream.size)
                     for g in stream.gens]) if stream.gens else np.zeros((0, hits, stream.size))


class _View:
    """What scheduler._check reads (nodes, outputs batch-last, batch), built from failures."""

    first_nonfinite = _Run.first_nonfinite

    def __init__(self, plan: Plan, codes, scenarios, outs):
        self.nodes, self.batch = plan.nodes, plan.batch
        self.outs = [[np.zeros((*s, plan.batch)) for s in nd.output_shapes]
                     for nd in plan.nodes]
        for b in scenarios:
            i, j = codes[outs[b]]
            self.outs[i][j][..., b] = np.nan


def _carried(plan: Plan, spec) -> dict:
    """name -> (B, ...) array: the parameters, states and held outputs the entry reads."""
    carried = {}
    for a in spec:
        nd = plan.nodes[a.node]
        if a.kind == "param":
            carried[a.name] = _c(nd.arrays[a.item])
        elif a.kind == "state":
            carried[a.name] = _c(nd.x0)
        elif a.kind == "out":
            carried[a.name] = np.zeros((plan.batch, *nd.output_shapes[a.item]))
    return carried


def probe_args(plan: Plan) -> tuple:
    """Arguments of a call of ``run`` that does no work (no scenario, no tick) but has the
    run's argument types: what compiling needs."""
    batch = plan.batch
    carried = _carried(plan, codegen.arguments(plan))
    arrays = []
    for a in codegen.arguments(plan):
        if a.kind == "noise":
            arrays.append(np.zeros((batch, 0, plan.nodes[a.node].noise)))
        elif a.kind == "log":
            arrays.append(np.zeros((1, batch, *plan.logged[a.node].shape)))
        else:
            arrays.append(carried[a.name])
    return (0, 0, 0, 0, plan.n_steps, plan.dt, True, np.zeros(batch, dtype=bool),
            np.full(batch, -1, dtype=np.int64), np.full(batch, -1, dtype=np.int64),
            np.zeros(0), *arrays)


class _Engine:
    """The entry that runs the next chunk: Python or numba, switched when a build is ready."""

    def __init__(self, plan: Plan, tier: str, progress: bool, meta: dict):
        if tier not in TIERS:
            raise ValueError(f"tier must be one of {TIERS}, got {tier!r}")
        self.plan, self.progress, self.meta = plan, progress, meta
        self.background = None
        self.pool = None
        started = _time.perf_counter()
        if tier == "tiered" and build.cached(plan):
            tier = "compiled"
        if tier == "tiered":
            try:
                self.background = build.Background(plan, probe_args(plan))
                self._note(f"acsflow: {build.describe(plan)}: the generated loop runs in "
                           "Python now while the fused loop compiles in the background")
            except pickle_errors() as exc:  # a block a new process cannot import
                self._note(f"acsflow: compiling here ({exc.__class__.__name__}: a block "
                           "made at run time)")
                tier = "compiled"
        if tier == "compiled":
            self._compiled(probe_args(plan))
        else:
            self.entry, self.threaded = build.python_entry(plan), False
            meta.update(engine="python", compile_time_s=_time.perf_counter() - started,
                        compile_cached=False)

    def _compiled(self, probe, progress: bool = True) -> None:
        self.entry, seconds, hit = build.compiled_entry(self.plan, probe,
                                                        self.progress and progress)
        self.meta.update(engine="compiled", compile_time_s=seconds, compile_cached=hit)
        self.threaded = True

    def _note(self, text: str, bar=None) -> None:
        if not self.progress:
            return
        if bar is not None:
            bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr)

    def maybe_switch(self, tick: int, bar=None) -> None:
        """At a chunk boundary: take the background build if it has finished."""
        if self.background is None:
            return
        failure = self.background.poll()
        if failure is None:
            return
        elapsed, self.background = self.background.elapsed, None
        t = tick * self.plan.dt
        if failure:
            self.meta["engine"] = f"python (background compile failed: {failure})"
            self._note(f"acsflow: the background compile failed ({failure}); staying in "
                       "Python", bar)
            return
        compile_time = self.meta["compile_time_s"]
        self._compiled(probe_args(self.plan), progress=False)
        self.meta.update(engine=f"python, then compiled from t = {t:g} s",
                         compile_time_s=compile_time, background_compile_s=elapsed)
        self._note(f"acsflow: fused loop compiled in {elapsed:.1f} s (background); "
                   f"compiled from t = {t:g} s", bar)

    def __call__(self, batch: int, fixed: tuple) -> None:
        parts = build_shares(batch) if self.threaded else [(0, batch)]
        if len(parts) == 1:
            self.entry(0, batch, *fixed)
            return
        if self.pool is None:
            self.pool = ThreadPoolExecutor(len(parts))
        entry = self.entry  # the numba build releases the GIL: one share per thread
        list(self.pool.map(lambda part: entry(*part, *fixed), parts))

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown()
        if self.background is not None and self.background.poll() is None:
            self.meta["engine"] += " (the fused loop goes on compiling for the next run)"
            self._note("acsflow: the fused loop goes on compiling in the background "
                       f"(pid {self.background.pid}): the next run of this structure "
                       "uses it")


def pickle_errors() -> tuple:
    import pickle

    return (pickle.PicklingError, TypeError, AttributeError)


def build_shares(batch: int) -> list[tuple[int, int]]:
    """[b0, b1) ranges splitting ``batch`` scenarios evenly over numba's thread count."""
    import numba

    threads = max(1, min(numba.get_num_threads(), batch))
    edges = [batch * i // threads for i in range(threads + 1)]
    return list(zip(edges[:-1], edges[1:], strict=True))


def simulate_compiled(plan: Plan, sinks=(), options: RunOptions | None = None,
                      tier: str = "compiled") -> Results:
    """Run ``plan`` with the generated loop; same contract as scheduler.simulate.

    ``tier``: ``"compiled"`` (the numba build, cached or compiled first), ``"python"``
    (the same loop run by Python, no compile) or ``"tiered"`` (Python at once, the numba
    build from the chunk after a background compile finished; the cached build at once).
    ``meta`` adds ``backend = "compiled"``, ``engine`` (which ran), ``compile_time_s``
    (what the run waited for: compile or cache load) and ``compile_cached`` (numba's
    on-disk cache served the machine code).
    """
    options = options or RunOptions()
    started = _time.perf_counter()
    dt, n, every, batch = plan.dt, plan.n_steps, plan.log_every, plan.batch
    n_log = n // every + 1
    logs = {s.key: np.full((n_log, batch, *s.shape), np.nan) for s in plan.logged}
    meta = dict(_meta(plan), backend="compiled")
    results = Results(np.arange(n_log) * (every * dt), logs,
                      {s.key: s.unit for s in plan.logged}, meta)
    engine = _Engine(plan, tier, options.progress, meta)
    failed = np.zeros(batch, dtype=bool)
    fail_tick = np.full(batch, -1, dtype=np.int64)
    fail_out = np.full(batch, -1, dtype=np.int64)
    seeds = plan.diagram.simulation.seeds
    streams = {nd.index: NoiseStream(seeds, nd.path, nd.noise) for nd in plan.nodes
               if nd.block.rate.kind == "discrete" and nd.noise}
    draws_per_tick = sum(plan.nodes[i].noise / plan.nodes[i].every for i in streams)
    spec = codegen.arguments(plan)
    codes = codegen.output_codes(plan)
    carried = _carried(plan, spec)  # name -> (B, ...): parameters, states and outputs
    w_empty = np.zeros(0)
    stop = options.on_nonfinite != "mark"

    def call(k0, k1):
        last = min(k1, n)  # the final tick n makes no update
        args = []
        for a in spec:
            if a.kind == "noise":
                nd = plan.nodes[a.node]
                args.append(_draw(streams[a.node], codegen.noise_rows(nd.every, k0, last)))
            elif a.kind == "log":
                args.append(logs[plan.logged[a.node].key])
            else:
                args.append(carried[a.name])
        step = dt if engine.threaded else np.float64(dt)  # Python: x/0 -> inf (python_entry)
        engine(batch, (k0, k1, n, step, stop, failed, fail_tick, fail_out, w_empty, *args))

    def report(filled):
        """Non-finite outputs found in the last chunk, reported as the interpreter does."""
        for tick in sorted(set(fail_tick[fail_tick >= 0].tolist())):
            view = _View(plan, codes, np.flatnonzero(fail_tick == tick), fail_out)
            _check(view, failed, tick * dt, options, results, min(filled, tick // every + 1))
        fail_tick[:] = -1

    # Noise is drawn per chunk: keep its buffers to ~16 MB.
    max_chunk = int(min(1e7, max(1000, 2e6 / max(draws_per_tick * batch, 1e-9))))
    chunk = options.chunk_steps or min(1000 if engine.threaded else 100, max_chunk)
    bar = _progress(n, options.progress)
    k, filled = 0, 0
    ck = checkpoint.session(plan, "compiled", options)
    if ck is not None:  # states and held outputs change in place: a snapshot copies them
        run_state = {a.name: carried[a.name] for a in spec if a.kind in ("state", "out")}
        ck.attach(logs, meta)
        if ck.resume is not None:
            k, filled = ck.restore_compiled(run_state, streams, logs, failed, meta)
    try:
        while k <= n:
            if ck is not None:
                ck.mark_compiled(k, filled, failed, run_state, streams)  # a chunk boundary
            engine.maybe_switch(k, bar)
            k1 = min(k + chunk, n + 1)
            t_chunk = _time.perf_counter()
            call(k, k1)
            filled = (k1 - 1) // every + 1  # rows whose ticks have all been computed
            report(filled)
            if bar is not None:
                bar.update(min(k1, n) - k)
            if not options.chunk_steps:  # aim at CHUNK_SECONDS of work per chunk
                rate = (k1 - k) / max(_time.perf_counter() - t_chunk, 1e-6)
                floor = 1000 if engine.threaded else 100
                chunk = int(min(max(rate * CHUNK_SECONDS, floor), max_chunk))
            k = k1
            _flush(sinks, results, filled)
    except KeyboardInterrupt:
        if ck is not None:
            ck.save_last("interrupted")
        meta["interrupted"] = True
        meta["interrupted_at_s"] = float(min(k, n) * dt)
        _truncate(results, filled)
    except BaseException:
        if ck is not None:
            ck.save_last("error")
        raise
    finally:
        if bar is not None:
            bar.close()
        engine.close()
    meta["failed_scenarios"] = np.flatnonzero(failed).tolist()
    meta["wall_time_s"] = _time.perf_counter() - started
    _flush(sinks, results, len(results.time))
    for sink in sinks:
        sink.close(results)
    return results
