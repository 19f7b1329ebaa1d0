"""The composed backend as an engine of the run driver: the glue of runtime/compose.py in chunks.

It is the compiled engine (:class:`acsflow.runtime.compiled.Compiled`: chunks, shares of
scenarios on threads, noise drawn per share, non-finite reports) over another layout: the
run state is carried between chunks in (B, ...) flat buffers (signals ``SIG``, integrated
states ``XC``, discrete ones ``XD``; parameters in ``Q``) and the logged signals are slots
of the signal buffer (``LOGIDX``): data, not code, so logging other signals never compiles.
The structure functions are C callbacks that cannot pass an exception up; what a kernel
raised is re-raised after the chunk (:class:`_KernelRaises`).

With ``fused_after`` (``auto`` with no fused build cached: runtime/backends.py) the fused
loop of the same plan compiles in the background (build.py, ``nice 5``) while this engine
steps, for the next run: the layouts differ, so this run does not switch to it.
"""

from __future__ import annotations

import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from acsflow.runtime import build, compose, partition
from acsflow.runtime import compose_build as cbuild
from acsflow.runtime.build import c_array as _c
from acsflow.runtime.codegen import noise_rows, output_codes
from acsflow.runtime.compiled import Compiled, _draw, build_shares, pickle_errors, threads
from acsflow.runtime.compiled import probe_args as fused_probe
from acsflow.runtime.driver import RunOptions, drive
from acsflow.runtime.graph import Plan
from acsflow.runtime.noise import NoiseStream
from acsflow.runtime.results import Results


def carried_arrays(plan: Plan) -> dict:
    """name -> (B, ...) array: every scenario's parameter values (``Q``), and the run state
    carried between chunks: every signal (``SIG``: discrete leaves hold theirs across
    chunks), the integrated states (``XC``) and the discrete ones (``XD``), in the layout of
    the flat buffers (runtime/partition.py)."""
    lay = cbuild.plan_build(plan).layout
    batch = plan.batch
    carried = {"SIG": np.zeros((batch, lay.n_sig)), "Q": np.zeros((batch, lay.n_q)),
               "XC": np.zeros((batch, lay.n_xc)), "XD": np.zeros((batch, lay.n_xd))}
    for nd in plan.nodes:
        if nd.x0.shape[1]:
            which, part = (("XC", lay.xc_slice(plan, nd.index)) if partition.integrated(nd)
                           else ("XD", lay.xd_slice(plan, nd.index)))
            carried[which][:, part] = nd.x0
    for inst in lay.instances:  # every scenario's parameter values, instance by instance
        for (loc, name), off in inst.q_off.items():
            values = _c(plan.nodes[inst.nodes[loc]].arrays[name]).reshape(batch, -1)
            start = inst.q_base + off
            carried["Q"][:, start:start + values.shape[1]] = values
    return carried


def log_index(plan: Plan) -> np.ndarray:
    """The slots of the logged signals in the flat signal buffer, in log order: the data
    (not the code) that says what is logged."""
    lay = cbuild.plan_build(plan).layout
    slots = [np.arange(lay.slot[s.node, s.output],
                       lay.slot[s.node, s.output] + partition.size(s.shape)) for s in plan.logged]
    return np.concatenate(slots).astype(np.int64) if slots else np.zeros(0, dtype=np.int64)


def log_arrays(plan: Plan, n_log: int) -> tuple[np.ndarray, dict]:
    """One (T, B, slots) buffer for every logged signal, allocated, not filled (the glue
    writes every row; a run that stops keeps only its final rows: runtime/driver.py), and
    each signal as a (T, B, *shape) view of its slots (the glue writes them by slot)."""
    sizes = [partition.size(s.shape) for s in plan.logged]
    buffer = np.empty((n_log, plan.batch, sum(sizes)))
    logs, start = {}, 0
    for s, n in zip(plan.logged, sizes, strict=True):
        part = buffer[:, :, start] if s.shape == () else buffer[:, :, start:start + n]
        if s.shape != ():
            part = part.view()
            part.shape = (n_log, plan.batch, *s.shape)  # a view, never a copy
        logs[s.key] = part
        start += n
    return buffer, logs


def probe_args(plan: Plan) -> tuple:
    """Arguments of a call of the glue's ``run`` that does no work (no scenario, no tick)
    but has the run's argument types: what compiling needs."""
    batch = plan.batch
    carried = carried_arrays(plan)
    arrays = [np.zeros((batch, 0, plan.nodes[a.node].noise)) for a in compose.arguments(plan)]
    logidx = log_index(plan)
    return (0, 0, 0, 0, plan.n_steps, plan.dt, True, np.zeros(batch, dtype=bool),
            np.full(batch, -1, dtype=np.int64), np.full(batch, -1, dtype=np.int64),
            plan.log_every, carried["SIG"], carried["XC"], carried["XD"], carried["Q"],
            np.zeros((1, batch, len(logidx))), logidx,
            np.zeros(len(cbuild.plan_build(plan).fn_order()), dtype=np.int64), *arrays)


class Composed(Compiled):
    """The composed glue as an engine of the run driver (runtime/driver.py)."""

    backend = "composed"

    def __init__(self, plan: Plan, fused_after: bool = False):
        super().__init__(plan, "compiled")
        self.fused_after = fused_after

    def open(self, run) -> None:
        """Compile or load the composed build now, set up the flat buffers, the log buffer
        (``run.logs`` become views of it) and the noise streams."""
        plan = self.plan
        self.progress, self.meta = run.options.progress, run.meta
        self.failed = run.failed
        b = cbuild.plan_build(plan)
        self.entry, seconds, hit = b.compiled_entry(probe_args(plan), self.progress)
        self.fn, self.threaded = b.fn, True
        self.meta.update(engine="composed", compile_time_s=seconds, compile_cached=hit,
                         build_wait_s=b.waited, plan_key=b.key[:12])
        if self.fused_after and not build.cached(plan):
            self._start_fused()
        batch = plan.batch
        seeds = plan.diagram.simulation.seeds
        self.streams = {nd.index: NoiseStream(seeds, nd.path, nd.noise) for nd in plan.nodes
                        if nd.block.rate.kind == "discrete" and nd.noise}
        self.spec = compose.arguments(plan)
        self.codes = output_codes(plan)
        self.carried = carried_arrays(plan)
        self.run_state = {k: self.carried[k] for k in ("SIG", "XC", "XD")}  # changed in place
        self.log_index = log_index(plan)
        self.log, views = log_arrays(plan, plan.n_steps // plan.log_every + 1)
        run.logs.update(views)  # the same dict as run.results' signals
        self.logs = run.logs
        self.fail_tick = np.full(batch, -1, dtype=np.int64)
        self.fail_out = np.full(batch, -1, dtype=np.int64)
        self.stop = run.options.on_nonfinite != "mark"
        self.fixed_chunk = bool(run.options.chunk_steps)
        draws = sum(plan.nodes[i].noise / plan.nodes[i].every for i in self.streams)
        self.max_chunk = int(min(1e7, max(1000, 2e6 / max(draws * batch, 1e-9))))
        self.chunk = run.options.chunk_steps or min(self._floor(), self.max_chunk)

    def _start_fused(self) -> None:
        try:
            self.background = build.Background(self.plan, fused_probe(self.plan))
        except pickle_errors():  # a block a new process cannot import: no fused build
            return
        self._note(f"acsflow: the fused loop compiles in the background for the next run "
                   f"(pid {self.background.pid})")

    def advance(self, run, k0: int, k1: int) -> None:
        """Ticks [k0, k1) of every scenario, then the non-finite outputs they found."""
        plan, n = self.plan, self.plan.n_steps
        last = min(k1, n)  # the final tick n makes no update
        args, noise = [], []
        for a in self.spec:  # the noise rows of this chunk
            nd = plan.nodes[a.node]
            rows = noise_rows(nd.every, k0, last)
            noise.append((self.streams[a.node], np.empty((plan.batch, rows, nd.noise))))
            args.append(noise[-1][1])
        c = self.carried
        self._call(plan.batch, noise, (k0, k1, n, plan.dt, self.stop, self.failed,
                                       self.fail_tick, self.fail_out, plan.log_every,
                                       c["SIG"], c["XC"], c["XD"], c["Q"], self.log,
                                       self.log_index, self.fn, *args))
        for tick in sorted(set(self.fail_tick[self.fail_tick >= 0].tolist())):
            run.nonfinite(tick, self._finder(tick))
        self.fail_tick[:] = -1

    def maybe_switch(self, tick: int, bar=None) -> None:
        """The fused loop's background build serves the next run: say when it is ready."""
        if self.background is None or self.background.poll() is None:
            return
        failure, elapsed = self.background.poll(), self.background.elapsed
        self.background = None
        self.meta["background_compile_s"] = elapsed
        state = f"failed ({failure})" if failure else "is ready: the next run uses it"
        self._note(f"acsflow: the fused loop's background build {state} ({elapsed:.1f} s)",
                   bar)

    def _call(self, batch: int, noise: list, fixed: tuple) -> None:
        """The chunk's shares of scenarios (as the compiled engine's), with what a kernel
        raised inside a structure function re-raised after the chunk."""
        entry = self.entry

        def share(part):
            for stream, out in noise:
                _draw(stream, out, *part)
            entry(*part, *fixed)

        parts = build_shares(batch)
        with _KernelRaises() as raised:
            if len(parts) == 1:
                share(parts[0])
            else:
                if self.pool is None:
                    self.pool = ThreadPoolExecutor(threads(batch))
                list(self.pool.map(share, parts))
        if raised.first is not None:
            raise raised.first


class _KernelRaises:
    """Catches what a kernel raised inside the numba build: a structure function is a C
    callback, which cannot pass an exception up, so numba reports it as "unraisable"
    (``sys.unraisablehook``); the first one is re-raised after the chunk, and the run driver
    reports it (runtime/driver.py) instead of stepping on as if nothing happened."""

    first: BaseException | None = None

    def __enter__(self):
        self.saved = sys.unraisablehook

        def hook(info):
            if self.first is None and info.exc_value is not None:
                self.first = info.exc_value
        sys.unraisablehook = hook
        return self

    def __exit__(self, *exc):
        sys.unraisablehook = self.saved
        return False


def simulate_composed(plan: Plan, sinks=(), options: RunOptions | None = None,
                      fused_after: bool = False) -> Results:
    """Run ``plan`` with the composed build; same contract as scheduler.simulate. ``meta``
    has ``backend = "composed"``, ``engine``, ``compile_time_s`` (compile, cache load or
    wait) and ``compile_cached``. ``fused_after``: compile the fused loop in the background
    for the next run."""
    return drive(plan, Composed(plan, fused_after), sinks, options)
