"""The interpreted fixed-step scheduler: integer ticks, multi-rate, batch axis.

At each tick k (t = k·dt):
  1. outputs, in the plan's call schedule; a discrete block computes them only at its hits
     (k % every == 0) and holds them in between (zero-order hold across rates);
  2. logging, every ``log_every`` ticks, into preallocated arrays;
  3. discrete updates of the blocks with a hit (random blocks get their draws);
  4. the continuous states advance by dt with the integrator; at its intermediate stages
     only continuous-rate outputs are re-evaluated, discrete outputs stay held.
The scheduler owns every run-time value; blocks are called as pure functions
(vectorised over the batch where they allow it, see ``calls``). This module is the
interpreted *engine*; chunks, logs, non-finite reports, sinks, checkpoints and Ctrl-C
belong to the run driver (runtime/driver.py), which the compiled engine shares.
"""

from __future__ import annotations

import numpy as np

from acsflow.runtime import calls
from acsflow.runtime.calls import batch_first, batch_last
from acsflow.runtime.driver import NonFiniteError, RunOptions, drive  # noqa: F401 - API
from acsflow.runtime.graph import CONTINUOUS, DISCRETE, Plan
from acsflow.runtime.integrators import INTEGRATORS
from acsflow.runtime.noise import NoiseStream
from acsflow.runtime.results import Results
from acsflow.runtime.shapes import noise_shape, state_shape


class RunState:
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
        # the shapes kernels see states and draws in (a float for shape (): runtime/shapes)
        self.x_shape = [state_shape(n.block, n.values) for n in plan.nodes]
        self.w_shape = [noise_shape(n.block, n.values) for n in plan.nodes]

    def inputs(self, n) -> list:
        outs = self.outs
        return [outs[s][k] for s, k in n.inputs]

    def evaluate(self, n, t: float) -> None:
        i = n.index
        self.outs[i] = calls.output(n, t, self.xs[i], self.inputs(n), self.params[i], self.batch,
                                    self.x_shape[i])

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
                                          self.batch, self.x_shape[i], self.w_shape[i])

    def _derivative(self, n, t: float):
        i = n.index
        return calls.derivative(n, t, self.xs[i], self.inputs(n), self.params[i], self.batch,
                                self.x_shape[i])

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


class Interpreted:
    """The interpreter as an engine of the run driver (runtime/driver.py): tick by tick,
    every tick boundary a consistent point; sinks every ``chunk_steps`` ticks (default
    ~1 % of the run, a whole number of log intervals). ``state`` may be a RunState
    subclass (the block harness feeds its inputs that way)."""

    backend = "interpreted"

    def __init__(self, plan: Plan, state: RunState | None = None):
        self.plan = plan
        self.state = state if state is not None else RunState(plan)
        self.chunk = 0

    def open(self, run) -> None:
        n, every = self.plan.n_steps, self.plan.log_every
        self.chunk = run.options.chunk_steps or max(every, (n // 100) // every * every or every)

    def chunk_end(self, k: int) -> int:
        return min((k // self.chunk + 1) * self.chunk, self.plan.n_steps + 1)

    def advance(self, run, k0: int, k1: int) -> None:
        plan, state, logs = self.plan, self.state, run.logs
        dt, n, every = plan.dt, plan.n_steps, plan.log_every
        for k in range(k0, k1):
            if k > k0:
                run.boundary(k)
            t = k * dt
            state.outputs(t, k)
            if k % every == 0:
                row = k // every
                for s in plan.logged:
                    logs[s.key][row] = batch_first(state.outs[s.node][s.output])
                run.filled = row + 1
                run.nonfinite(k, state.first_nonfinite)
            if k == n:
                break
            state.updates(t, k)
            state.integrate(t, dt)

    def timed(self, steps: int, seconds: float) -> None:
        pass

    def before_chunk(self, k: int, bar=None) -> None:
        pass

    def close(self) -> None:
        pass

    def mark(self, ck, k: int, filled: int, failed: np.ndarray) -> None:
        ck.mark_interpreted(self.state, k, filled, failed)

    def restore(self, ck, logs, failed, meta) -> tuple[int, int]:
        return ck.restore_interpreted(self.state, logs, failed, meta)


def simulate(plan: Plan, sinks=(), options: RunOptions | None = None) -> Results:
    """Run ``plan`` with the interpreter (see :func:`acsflow.runtime.driver.drive`)."""
    return drive(plan, Interpreted(plan), sinks, options)
