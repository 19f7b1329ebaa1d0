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
* :class:`Compiled` is the entry's engine for the run driver (runtime/driver.py), which
  calls it in chunks (~0.5 s of work) and owns logs, sinks, checkpoints and Ctrl-C. A
  chunk cuts the batch into shares (several per numba thread, taken in turn by a thread
  pool; the numba build releases the GIL); each share first draws its scenarios' noise
  rows, (hits, size) per random node, from the same :class:`NoiseStream` generators as the
  interpreter, then steps them. After the chunk it hands the non-finite outputs found at
  log ticks to the driver (stop or mark). States and held outputs are carried between
  chunks in (B, ...) arrays; chunk boundaries are the consistent points.
"""

from __future__ import annotations

import sys
import time as _time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from acsflow.runtime import build, codegen
from acsflow.runtime.build import c_array as _c
from acsflow.runtime.driver import RunOptions, drive
from acsflow.runtime.graph import Plan
from acsflow.runtime.jitops import register_ops  # noqa: F401 - the backend's API
from acsflow.runtime.noise import NoiseStream
from acsflow.runtime.results import Results

CHUNK_SECONDS = 0.5
"""Target wall time of one chunk between returns to Python."""
TIERS = ("compiled", "python", "tiered")


def _draw(stream: NoiseStream, out: np.ndarray, b0: int, b1: int) -> None:
    """Scenarios [b0, b1)'s next noise rows into ``out[b]`` (hits, size): a generator's stream
    is the same however it is cut, so these are the rows NoiseStream.draw() would give in
    turn. Called by the thread that then steps those scenarios."""
    if out.shape[1]:
        for b in range(b0, b1):
            stream.gen(b).standard_normal(out=out[b].reshape(-1))


def _carried(plan: Plan, spec) -> dict:
    """name -> (B, ...) array: the parameters, states and held outputs the entry reads."""
    carried = {}
    for a in spec:
        if a.kind in ("log", "noise"):  # a log argument's node is its index into plan.logged
            continue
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


def compiled_support(plan: Plan, progress: bool = False) -> list[str]:
    """Blocks (``path (Type): reason``) that keep ``plan`` off this backend; empty when it
    compiles (runtime/build.py ``compiled_support`` with :func:`probe_args`)."""
    return build.compiled_support(plan, lambda: probe_args(plan), progress)


class Compiled:
    """The generated loop as an engine of the run driver (runtime/driver.py): Python or
    numba, switched at a chunk boundary when a background build is ready."""

    backend = "compiled"

    def __init__(self, plan: Plan, tier: str = "compiled"):
        if tier not in TIERS:
            raise ValueError(f"tier must be one of {TIERS}, got {tier!r}")
        self.plan, self.tier = plan, tier
        self.background = None
        self.pool = None

    def open(self, run) -> None:
        """Pick the entry (compiling or loading it now for ``"compiled"``), set up the
        carried arrays and noise streams."""
        plan = self.plan
        self.progress, self.meta = run.options.progress, run.meta
        self.logs, self.failed = run.logs, run.failed
        self._select(self.tier)
        batch = plan.batch
        seeds = plan.diagram.simulation.seeds
        self.streams = {nd.index: NoiseStream(seeds, nd.path, nd.noise) for nd in plan.nodes
                        if nd.block.rate.kind == "discrete" and nd.noise}
        self.spec = codegen.arguments(plan)
        self.codes = codegen.output_codes(plan)
        self.carried = _carried(plan, self.spec)  # name -> (B, ...): params, states, outputs
        self.run_state = {a.name: self.carried[a.name] for a in self.spec
                          if a.kind in ("state", "out")}  # what changes in place
        self.fail_tick = np.full(batch, -1, dtype=np.int64)
        self.fail_out = np.full(batch, -1, dtype=np.int64)
        self.w_empty = np.zeros(0)
        self.stop = run.options.on_nonfinite != "mark"
        self.fixed_chunk = bool(run.options.chunk_steps)
        # Noise is drawn per chunk: keep its buffers to ~16 MB.
        draws = sum(plan.nodes[i].noise / plan.nodes[i].every for i in self.streams)
        self.max_chunk = int(min(1e7, max(1000, 2e6 / max(draws * batch, 1e-9))))
        self.chunk = run.options.chunk_steps or min(self._floor(), self.max_chunk)

    def _select(self, tier: str) -> None:
        plan = self.plan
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
            self.meta.update(engine="python", compile_time_s=_time.perf_counter() - started,
                             compile_cached=False, plan_key=build.paths(plan)[0][:12])

    def _floor(self) -> int:
        return 1000 if self.threaded else 100

    # ----- the driver's calls -----
    def chunk_end(self, k: int) -> int:
        return min(k + self.chunk, self.plan.n_steps + 1)

    def advance(self, run, k0: int, k1: int) -> None:
        """Ticks [k0, k1) of every scenario, then the non-finite outputs they found."""
        plan, n = self.plan, self.plan.n_steps
        last = min(k1, n)  # the final tick n makes no update
        args, noise = [], []
        for a in self.spec:
            if a.kind == "noise":
                nd = plan.nodes[a.node]
                rows = codegen.noise_rows(nd.every, k0, last)
                noise.append((self.streams[a.node], np.empty((plan.batch, rows, nd.noise))))
                args.append(noise[-1][1])
            elif a.kind == "log":
                args.append(self.logs[plan.logged[a.node].key])
            else:
                args.append(self.carried[a.name])
        step = plan.dt if self.threaded else np.float64(plan.dt)  # Python: x/0 -> inf
        self._call(plan.batch, noise, (k0, k1, n, step, self.stop, self.failed,
                                       self.fail_tick, self.fail_out, self.w_empty, *args))
        for tick in sorted(set(self.fail_tick[self.fail_tick >= 0].tolist())):
            run.nonfinite(tick, self._finder(tick))
        self.fail_tick[:] = -1

    def _finder(self, tick: int):
        """find(failed) for tick ``tick``: the failing scenarios in the interpreter's order
        (first output in node/output order, then scenario)."""
        scenarios = np.flatnonzero(self.fail_tick == tick).tolist()
        order = sorted(scenarios, key=lambda b: (int(self.fail_out[b]), b))
        nodes = self.plan.nodes

        def find(failed):
            for b in order:
                if not failed[b]:
                    i, j = self.codes[self.fail_out[b]]
                    return nodes[i], nodes[i].block.outputs[j].name, b
            return None

        return find

    def timed(self, steps: int, seconds: float) -> None:
        """Aim at CHUNK_SECONDS of work per chunk (unless the chunk size was given)."""
        if not self.fixed_chunk:
            rate = steps / max(seconds, 1e-6)
            self.chunk = int(min(max(rate * CHUNK_SECONDS, self._floor()), self.max_chunk))

    def before_chunk(self, k: int, bar=None) -> None:
        self.maybe_switch(k, bar)

    def mark(self, ck, k: int, filled: int, failed: np.ndarray) -> None:
        ck.mark_compiled(k, filled, failed, self.run_state, self.streams)

    def restore(self, ck, logs, failed, meta) -> tuple[int, int]:
        return ck.restore_compiled(self.run_state, self.streams, logs, failed, meta)

    def _compiled(self, probe, progress: bool = True) -> None:
        self.entry, seconds, hit = build.compiled_entry(self.plan, probe,
                                                        self.progress and progress)
        self.meta.update(engine="compiled", compile_time_s=seconds, compile_cached=hit,
                         build_wait_s=build.WAITED.get(build.paths(self.plan)[1], 0.0),
                         plan_key=build.paths(self.plan)[0][:12])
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

    def _call(self, batch: int, noise: list, fixed: tuple) -> None:
        """The chunk's shares of scenarios, each drawing its noise and then stepping (the
        numba build releases the GIL: shares run in parallel, several per thread, taken in
        turn so that a thread slowed by other work takes fewer)."""
        entry = self.entry

        def share(part):
            for stream, out in noise:
                _draw(stream, out, *part)
            entry(*part, *fixed)

        parts = build_shares(batch) if self.threaded else [(0, batch)]
        if len(parts) == 1:
            share(parts[0])
            return
        if self.pool is None:
            self.pool = ThreadPoolExecutor(threads(batch))
        list(self.pool.map(share, parts))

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


SHARES_PER_THREAD = 4
"""A batch is cut into this many shares per thread (dynamic balance on a shared machine)."""


def threads(batch: int) -> int:
    """Threads for ``batch`` scenarios: numba's thread count, at most one per scenario."""
    import numba

    return max(1, min(numba.get_num_threads(), batch))


def build_shares(batch: int) -> list[tuple[int, int]]:
    """[b0, b1) ranges cutting ``batch`` scenarios into SHARES_PER_THREAD even shares per
    thread (one share for one thread)."""
    count = threads(batch)
    count = 1 if count == 1 else min(batch, count * SHARES_PER_THREAD)
    edges = [batch * i // count for i in range(count + 1)]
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
    return drive(plan, Compiled(plan, tier), sinks, options)
