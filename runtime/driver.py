"""The one run driver: chunks, logging, non-finite reports, sinks, checkpoints, Ctrl-C.

An *engine* advances the run state; the driver owns everything else. Two engines plug in:
the interpreter (:class:`acsflow.runtime.scheduler.Interpreted`, the reference semantics,
tick by tick) and the generated loop (:class:`acsflow.runtime.compiled.Compiled`, numba or
run by Python). :class:`acsflow.runtime.harness.BlockHarness` drives one block alone with
the interpreter through it too. An engine has:

* ``backend``: ``"interpreted"`` or ``"compiled"`` (results' ``meta`` and checkpoints);
* ``open(run)``: set up against the driver's logs, failure flags and ``meta``;
* ``chunk_end(k)``: the tick after the chunk that starts at tick ``k`` (at most ``n + 1``);
* ``advance(run, k0, k1)``: ticks ``[k0, k1)``: outputs, logging into ``run.logs``,
  updates, the integrator step. It calls ``run.boundary(k)`` at every consistent point
  inside the chunk it can resume from and ``run.nonfinite(tick, find)`` for log ticks
  with a non-finite output (``find(failed)`` gives the first ``(node, output name,
  scenario)`` not yet failed, in node/output order, or None);
* ``timed(steps, seconds)``: told how long the chunk took (may resize the next ones);
* ``before_chunk(k, bar)``, ``close()``: tier switches and clean-up (compiled);
* ``mark(ck, k, filled, failed)``, ``restore(ck, logs, failed, meta) -> (k, filled)``:
  its state in and out of a checkpoint (runtime/checkpoint.py).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np

from acsflow.runtime import checkpoint
from acsflow.runtime.graph import Plan
from acsflow.runtime.probe import kernel_failure
from acsflow.runtime.results import Results, TimeAxis


class NonFiniteError(RuntimeError):
    """A NaN or inf appeared in a signal; ``results`` holds what was computed before."""

    def __init__(self, message: str, results: Results):
        super().__init__(message)
        self.results = results


class KernelError(NonFiniteError):
    """An exception stopped the run, raised by a block's kernel as a rule (runtime/probe.py
    names the block, its module's file:line and t); ``results`` holds what was computed
    before (the caller keeps them: a partial file)."""


@dataclass
class RunOptions:
    """How to run: ``on_nonfinite`` is ``"stop"`` or ``"mark"`` (flag the scenario, go on)."""

    on_nonfinite: str = "stop"
    progress: bool = False
    chunk_steps: int = 0  # sinks are called every chunk (0: the engine's default)
    checkpoint: str | None = None  # write checkpoints here (runtime/checkpoint.py)
    checkpoint_every_s: float = 30.0  # ... every so many seconds of wall time
    resume: str | None = None  # continue from this checkpoint


class Run:
    """What the driver keeps for one run and shows the engine: plan, options, log arrays
    (T, B, ...), ``results``, ``meta``, ``failed`` flags (B,), and the tick ``k`` and log
    rows ``filled`` reached (rows below ``filled`` are final).

    The log arrays are allocated, not filled (``np.empty``: the engine writes every row
    once); a run that stops keeps only its ``filled`` rows (:func:`truncate`), so no
    unwritten row is ever shown. The time axis is kept as (0, log step, T): no array."""

    def __init__(self, plan: Plan, options: RunOptions, backend: str):
        self.plan, self.options = plan, options
        n_log = plan.n_steps // plan.log_every + 1
        self.logs = {s.key: np.empty((n_log, plan.batch, *s.shape)) for s in plan.logged}
        self.meta = dict(base_meta(plan), backend=backend)
        self.results = Results(TimeAxis(0.0, plan.log_every * plan.dt, n_log), self.logs,
                               {s.key: s.unit for s in plan.logged}, self.meta)
        self.failed = np.zeros(plan.batch, dtype=bool)
        self.k = self.filled = self.k1 = 0  # k1: the end of the chunk being run
        self.ck: checkpoint.Checkpointer | None = None
        self.engine = None

    def boundary(self, k: int) -> None:
        """Tick ``k`` is about to start; ticks before it are done (a consistent point)."""
        self.k = k
        self.filled = -(-k // self.plan.log_every)
        if self.ck is not None:
            self.engine.mark(self.ck, k, self.filled, self.failed)

    def nonfinite(self, tick: int, find) -> None:
        """Report tick ``tick``'s non-finite outputs: stop (NonFiniteError) or mark."""
        found = find(self.failed)
        while found is not None:
            node, port, b = found
            message = (f"non-finite value in {node.path}.{port} ({node.block.__name__}), "
                       f"scenario {b}, at t = {tick * self.plan.dt:g} s")
            if self.options.on_nonfinite != "mark":
                self.meta["error"] = message
                truncate(self.results, tick // self.plan.log_every)
                raise NonFiniteError(message, self.results)
            self.failed[b] = True
            self.meta.setdefault("failures", []).append(message)
            found = find(self.failed)


def drive(plan: Plan, engine, sinks=(), options: RunOptions | None = None) -> Results:
    """Run ``plan`` on ``engine`` to the end and return its logged signals.

    ``sinks`` receive ``sink.write(results, filled)`` after every chunk (the first
    ``filled`` rows are final) and ``sink.close(results)`` at the end. Ctrl-C stops early:
    the results logged so far are returned with ``meta['interrupted'] = True``. With
    ``options.checkpoint``, a checkpoint of the last consistent point is written
    periodically, on Ctrl-C and on an exception; ``options.resume`` continues from one.
    """
    options = options or RunOptions()
    started = _time.perf_counter()
    run = Run(plan, options, engine.backend)
    run.engine = engine
    engine.open(run)
    n, meta, results = plan.n_steps, run.meta, run.results
    bar = _progress(n, options.progress)
    run.ck = ck = checkpoint.session(plan, engine.backend, options)
    if ck is not None:
        ck.attach(run.logs, meta)
        if ck.resume is not None:
            run.k, run.filled = engine.restore(ck, run.logs, run.failed, meta)
    try:
        while run.k <= n:
            k = run.k
            run.boundary(k)
            engine.before_chunk(k, bar)
            k1 = run.k1 = engine.chunk_end(k)
            t_chunk = _time.perf_counter()
            engine.advance(run, k, k1)
            engine.timed(k1 - k, _time.perf_counter() - t_chunk)
            run.k, run.filled = k1, (k1 - 1) // plan.log_every + 1
            if bar is not None:
                bar.update(min(k1, n) - k)
            _flush(sinks, results, run.filled)
    except KeyboardInterrupt:
        if ck is not None:
            ck.save_last("interrupted")
        meta["interrupted"] = True
        meta["interrupted_at_s"] = float(min(run.k, n) * plan.dt)
        truncate(results, run.filled)
    except NonFiniteError:
        if ck is not None:
            ck.save_last("error")
        raise
    except Exception as exc:
        if ck is not None:
            ck.save_last("error")
        t0, t1 = min(run.k, n) * plan.dt, min(run.k1, n) * plan.dt
        failure = kernel_failure(exc, plan, t0) or (  # no kernel frame: inside numba
            f"the run stopped between t = {t0:g} and {t1:g} s: {type(exc).__name__}: "
            f"{' '.join(str(exc).split()) or type(exc).__name__} (raised inside the "
            "compiled loop: --backend interpreted names the block and t)")
        meta["error"] = failure
        truncate(results, run.filled)
        raise KernelError(failure, results) from exc
    except BaseException:
        if ck is not None:
            ck.save_last("error")
        raise
    finally:
        if bar is not None:
            bar.close()
        engine.close()
    meta["failed_scenarios"] = np.flatnonzero(run.failed).tolist()
    meta["wall_time_s"] = _time.perf_counter() - started
    _flush(sinks, results, results.samples)
    for sink in sinks:
        sink.close(results)
    return results


def truncate(results: Results, filled: int) -> None:
    """Keep the first ``filled`` log rows (the rows after them were never written)."""
    results.head(filled)


def _flush(sinks, results: Results, filled: int) -> None:
    for sink in sinks:
        sink.write(results, filled)


def base_meta(plan: Plan) -> dict:
    """What every result's ``meta`` says about the run (the engine adds its own)."""
    sim = plan.diagram.simulation
    return {
        "diagram": plan.diagram.name, "file": plan.diagram.file, "dt": plan.dt,
        "duration": sim.duration, "integrator": sim.integrator, "seeds": list(sim.seeds),
        "batch": plan.batch,
    }


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="step", unit_scale=True, leave=False, mininterval=0.5)
