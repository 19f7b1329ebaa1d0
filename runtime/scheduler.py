"""The interpreted fixed-step scheduler: integer ticks, multi-rate, batch axis.

At each tick k (t = k·dt):
  1. outputs, in the plan's call schedule; a discrete block computes them only at its hits
     (k % every == 0) and holds them in between (zero-order hold across rates);
  2. logging, every ``log_every`` ticks, into preallocated arrays;
  3. discrete updates of the blocks with a hit (random blocks get their draws);
  4. the continuous states advance by dt with the integrator; at its intermediate stages
     only continuous-rate outputs are re-evaluated, discrete outputs stay held.
The scheduler owns every run-time value; blocks are called as pure functions
(vectorised over the batch where they allow it, see ``calls``).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np

from acsflow.runtime import calls, checkpoint
from acsflow.runtime.calls import batch_first, batch_last
from acsflow.runtime.graph import CONTINUOUS, DISCRETE, Plan
from acsflow.runtime.integrators import INTEGRATORS
from acsflow.runtime.noise import NoiseStream
from acsflow.runtime.results import Results


class NonFiniteError(RuntimeError):
    """A NaN or inf appeared in a signal; ``results`` holds what was computed before."""

    def __init__(self, message: str, results: Results):
        super().__init__(message)
        self.results = results


@dataclass
class RunOptions:
    """How to run: ``on_nonfinite`` is ``"stop"`` or ``"mark"`` (flag the scenario, go on)."""

    on_nonfinite: str = "stop"
    progress: bool = False
    chunk_steps: int = 0  # sinks are called every chunk (0: ~1 % of the run)
    checkpoint: str | None = None  # write checkpoints here (runtime/checkpoint.py)
    checkpoint_every_s: float = 30.0  # ... every so many seconds of wall time
    resume: str | None = None  # continue from this checkpoint


class _Run:
    """Mutable run state for one simulation (never stored on blocks).

    Values are kept batch-last, the layout vectorised kernels take (see ``calls``):
    states (nx, B), signals (*shape, B), parameters (*shape, B).
    """

    def __init__(self, plan: Plan):
        self.plan = plan
        self.batch = plan.batch
        self.nodes = plan.nodes
        # Outputs start as zeros so that input tuples can always be built; a block never
        # reads an input its outputs do not declare (the feedthrough tests check this).
        self.outs: list = [
            [np.zeros((*shape, plan.batch)) for shape in n.output_shapes] for n in plan.nodes
        ]
        self.xs = [np.ascontiguousarray(n.x0.T) for n in plan.nodes]
        self.params = [[batch_last(n.arrays[q.name]) for q in n.block.params] for n in plan.nodes]
        self.calls = [plan.nodes[i] for i in plan.schedule]
        self.cont = [n for n in self.calls if n.kind == CONTINUOUS]
        self.integrated = [n for n in plan.nodes
                           if n.block.rate.kind == "continuous" and n.x0.shape[1] > 0]
        self.updated = [n for n in plan.nodes if n.block.rate.kind == "discrete"]
        seeds = plan.diagram.simulation.seeds
        self.noise = {n.index: NoiseStream(seeds, n.path, n.noise) for n in self.updated if n.noise}
        self.empty_w = np.zeros((0, plan.batch))
        self.method = INTEGRATORS[plan.diagram.simulation.integrator]

    def inputs(self, n) -> list:
        outs = self.outs
        return [outs[s][k] for s, k in n.inputs]

    def evaluate(self, n, t: float) -> None:
        i = n.index
        self.outs[i] = calls.output(n, t, self.xs[i], self.inputs(n), self.params[i], self.batch)

    def outputs(self, t: float, tick: int) -> None:
        for n in self.calls:
            if n.kind == DISCRETE and tick % n.every:
                continue
            self.evaluate(n, t)

    def updates(self, t: float, tick: int) -> None:
        for n in self.updated:
            if tick % n.every == 0:
                i = n.index
                w = self.noise[i].draw().T if n.noise else self.empty_w
                self.xs[i] = calls.update(n, t, self.xs[i], self.inputs(n), self.params[i], w,
                                          self.batch)

    def _derivative(self, n, t: float):
        i = n.index
        return calls.derivative(n, t, self.xs[i], self.inputs(n), self.params[i], self.batch)

    def derivatives(self, t: float, states):
        for n, x in zip(self.integrated, states, strict=True):
            self.xs[n.index] = x
        for n in self.cont:
            self.evaluate(n, t)
        return [self._derivative(n, t) for n in self.integrated]

    def integrate(self, t: float, dt: float) -> None:
        if not self.integrated:
            return
        k1 = [self._derivative(n, t) for n in self.integrated]
        states = [self.xs[n.index] for n in self.integrated]
        new = self.method.step(self.derivatives, t, states, dt, k1=k1)
        for n, x in zip(self.integrated, new, strict=True):
            self.xs[n.index] = x

    def first_nonfinite(self, failed: np.ndarray):
        """(node, output name, scenario) of the first non-finite output in order, else None."""
        for n in self.nodes:
            for o, y in zip(n.block.outputs, self.outs[n.index], strict=True):
                finite = np.isfinite(y).reshape(-1, self.batch).all(axis=0)
                bad = ~finite & ~failed
                if bad.any():
                    return n, o.name, int(np.flatnonzero(bad)[0])
        return None


def simulate(plan: Plan, sinks=(), options: RunOptions | None = None) -> Results:
    """Run ``plan`` to the end and return its logged signals.

    ``sinks`` receive ``sink.write(results, filled)`` as logged samples accumulate (the
    first ``filled`` rows are final) and ``sink.close(results)`` at the end. Ctrl-C stops
    early: the results logged so far are returned with ``meta['interrupted'] = True``.
    With ``options.checkpoint``, a
    checkpoint of the last tick boundary is written periodically, on Ctrl-C and on an
    exception; ``options.resume`` continues from one (runtime/checkpoint.py).
    """
    options = options or RunOptions()
    run = _Run(plan)
    dt, n = plan.dt, plan.n_steps
    every = plan.log_every
    n_log = n // every + 1
    batch = plan.batch
    logs = {s.key: np.full((n_log, batch, *s.shape), np.nan) for s in plan.logged}
    results = Results(np.arange(n_log) * (every * dt), logs,
                      {s.key: s.unit for s in plan.logged}, _meta(plan))
    failed = np.zeros(batch, dtype=bool)
    chunk = options.chunk_steps or max(every, (n // 100) // every * every or every)
    bar = _progress(n, options.progress)
    filled = start = 0
    started = _time.perf_counter()
    ck = checkpoint.session(plan, "interpreted", options)
    if ck is not None:
        ck.attach(logs, results.meta)
        if ck.resume is not None:
            start, filled = ck.restore_interpreted(run, logs, failed, results.meta)
    k = start
    try:
        for k in range(start, n + 1):
            if ck is not None:
                ck.mark_interpreted(run, k, filled, failed)  # a tick boundary
            t = k * dt
            run.outputs(t, k)
            if k % every == 0:
                row = k // every
                for s in plan.logged:
                    logs[s.key][row] = batch_first(run.outs[s.node][s.output])
                filled = row + 1
                _check(run, failed, t, options, results, filled)
            if k == n:
                break
            run.updates(t, k)
            run.integrate(t, dt)
            if (k + 1) % chunk == 0:
                _flush(sinks, results, filled)
                if bar is not None:
                    bar.update(chunk)
    except KeyboardInterrupt:
        if ck is not None:
            ck.save_last("interrupted")
        results.meta["interrupted"] = True
        results.meta["interrupted_at_s"] = float(k * dt)
        _truncate(results, filled)
    except BaseException:
        if ck is not None:
            ck.save_last("error")
        raise
    finally:
        if bar is not None:
            bar.close()
    results.meta["failed_scenarios"] = np.flatnonzero(failed).tolist()
    results.meta["wall_time_s"] = _time.perf_counter() - started
    _flush(sinks, results, len(results.time))
    for sink in sinks:
        sink.close(results)
    return results


def _check(run, failed, t, options, results, filled) -> None:
    found = run.first_nonfinite(failed)
    while found is not None:
        node, port, b = found
        message = (f"non-finite value in {node.path}.{port} ({node.block.__name__}), "
                   f"scenario {b}, at t = {t:g} s")
        if options.on_nonfinite != "mark":
            results.meta["error"] = message
            _truncate(results, filled - 1)
            raise NonFiniteError(message, results)
        failed[b] = True
        results.meta.setdefault("failures", []).append(message)
        found = run.first_nonfinite(failed)


def _truncate(results: Results, filled: int) -> None:
    filled = max(filled, 0)
    results.time = results.time[:filled]
    for key in results.signals:
        results.signals[key] = results.signals[key][:filled]


def _flush(sinks, results: Results, filled: int) -> None:
    for sink in sinks:
        sink.write(results, filled)


def _meta(plan: Plan) -> dict:
    sim = plan.diagram.simulation
    return {
        "diagram": plan.diagram.name, "file": plan.diagram.file, "dt": plan.dt,
        "duration": sim.duration, "integrator": sim.integrator, "seeds": list(sim.seeds),
        "batch": plan.batch, "backend": "interpreted",
    }


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="step", unit_scale=True, leave=False, mininterval=0.5)
