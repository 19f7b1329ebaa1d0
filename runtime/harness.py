"""Unit-testing one block in isolation (the library's blocks and users' own).

    h = BlockHarness(Gain, k=2.0)
    h.outputs(u=3.0)["y"]                    # -> 6.0
    h.simulate(10.0, dt=0.01, u=lambda t: 1) # one block alone over time

One scenario: the kernels are called exactly as the compiled backend calls them (floats
for scalar ports and parameters, arrays for vector ones) and results are unbatched. Built
with ``scenarios=[{...}, ...]``, the harness calls them as the interpreter does (the whole
batch at once for vectorised blocks) and every input and result has a leading batch axis.
"""

from __future__ import annotations

from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import numpy as np

from acsflow.blocks._core import Block, Out, Rate
from acsflow.runtime import calls
from acsflow.runtime.calls import batch_first, batch_last
from acsflow.runtime.driver import RunOptions, drive
from acsflow.runtime.graph import CONTINUOUS, DISCRETE, LoggedSignal, Node, Plan
from acsflow.runtime.loader import Simulation
from acsflow.runtime.params import batch_params, resolve_params
from acsflow.runtime.scheduler import Interpreted, RunState
from acsflow.runtime.shapes import declared_shape, noise_shape, state_shape


def _plain(a: np.ndarray):
    """A per-scenario value: float for a scalar, array otherwise."""
    return float(a) if np.ndim(a) == 0 else np.asarray(a, dtype=np.float64)


class BlockHarness:
    """Evaluate one block's kernels with fixed inputs, state and parameters."""

    def __init__(self, block: type[Block], scenarios: list[dict] | None = None, **params: Any):
        self.block = block
        self.batched = scenarios is not None
        scenarios = scenarios if scenarios is not None else [params]
        self.values = [resolve_params(block, s) for s in scenarios]
        self.batch = len(self.values)
        self.p, self.arrays = batch_params(block, self.values)
        self.nw = block.noise_size(self.values[0])
        self.x_shape = state_shape(block, self.values[0])  # the kernels' view (runtime/shapes)
        self.w_shape = noise_shape(block, self.values[0])

    # ----- shapes and conversions -----
    def input_shapes(self, inputs: dict[str, Any], batched: bool | None = None
                     ) -> dict[str, tuple]:
        """Input shapes: declared, or taken from the given values for ``like:`` ports
        (which carry a leading batch axis when ``batched``, by default the harness's)."""
        batched = self.batched if batched is None else batched
        shapes: dict[str, tuple] = {}
        for _ in range(2):  # ``like:`` chains are at most one hop long in practice
            for i in self.block.inputs:
                shape = declared_shape(i.shape, self.values[0], shapes)
                if shape is None and i.name in inputs:
                    given = np.shape(inputs[i.name])
                    shape = given[1:] if batched else given
                if shape is not None:
                    shapes[i.name] = tuple(shape)
        return shapes

    def _node(self, inputs: dict[str, Any], batched: bool | None = None):
        """What ``calls`` needs of a node: the block and its output shapes."""
        shapes = self.input_shapes(inputs, batched)
        outs = tuple(tuple(declared_shape(o.shape, self.values[0], shapes) or ())
                     for o in self.block.outputs)
        return SimpleNamespace(block=self.block, output_shapes=outs), shapes

    def _check_names(self, inputs: dict[str, Any]) -> None:
        names = [i.name for i in self.block.inputs]
        if set(inputs) != set(names):
            raise ValueError(f"{self.block.__name__}: inputs must be exactly {names}")

    def initial_state(self) -> np.ndarray:
        x0 = self.block.initial_state(self.arrays, self.batch)
        return x0 if self.batched else x0[0]

    def _x(self, x) -> np.ndarray:
        if x is None:
            return self.initial_state()
        return np.array(x, dtype=np.float64).reshape(self.initial_state().shape)

    # ----- kernels: one scenario directly, a batch through the runtime's calls -----
    def kernel_state(self, x: np.ndarray):
        """One scenario's (nx,) state as the compiled loop passes it to the kernels (in the
        state's declared shape: a float for shape ())."""
        return calls.scenario_shaped(np.asarray(x, dtype=np.float64)[:, None], 0, self.x_shape)

    def kernel_noise(self, w: np.ndarray):
        """One scenario's (noise,) draws as the compiled loop passes them (likewise)."""
        return calls.scenario_shaped(np.asarray(w, dtype=np.float64)[:, None], 0, self.w_shape)

    def _one(self, inputs, shapes):
        u = self.block.InputTuple(*[
            _plain(np.broadcast_to(np.asarray(inputs[i.name], float), shapes[i.name]))
            for i in self.block.inputs
        ])
        p = self.block.ParamTuple(*[_plain(self.arrays[q.name][0]) for q in self.block.params])
        return u, p

    def _many(self, inputs, shapes):
        u = [batch_last(np.ascontiguousarray(np.broadcast_to(
            np.asarray(inputs[i.name], float), (self.batch, *shapes[i.name]))))
            for i in self.block.inputs]
        p = [batch_last(self.arrays[q.name]) for q in self.block.params]
        return u, p

    def outputs(self, t: float = 0.0, x=None, **inputs) -> dict[str, np.ndarray]:
        """Output values at (t, x, inputs) by port name."""
        self._check_names(inputs)
        node, shapes = self._node(inputs)
        x = self._x(x)
        if not self.batched:
            u, p = self._one(inputs, shapes)
            ys = self.block.output(t, self.kernel_state(x), u, p)
            return {o.name: np.asarray(y, dtype=np.float64).reshape(s) for o, y, s in
                    zip(self.block.outputs, ys, node.output_shapes, strict=True)}
        u, p = self._many(inputs, shapes)
        ys = calls.output(node, t, x.T, u, p, self.batch, self.x_shape)
        return {o.name: batch_first(y) for o, y in zip(self.block.outputs, ys, strict=True)}

    def derivative(self, t: float = 0.0, x=None, **inputs) -> np.ndarray:
        """dx/dt of a continuous block."""
        self._check_names(inputs)
        node, shapes = self._node(inputs)
        x = self._x(x)
        if not self.batched:
            u, p = self._one(inputs, shapes)
            return np.asarray(self.block.derivative(t, self.kernel_state(x), u, p),
                              dtype=np.float64).reshape(x.shape)
        u, p = self._many(inputs, shapes)
        return calls.derivative(node, t, x.T, u, p, self.batch, self.x_shape).T

    def update(self, t: float = 0.0, x=None, w=None, **inputs) -> np.ndarray:
        """The next state of a discrete block; ``w`` are its standard-normal draws."""
        self._check_names(inputs)
        node, shapes = self._node(inputs)
        x = self._x(x)
        if not self.batched:
            u, p = self._one(inputs, shapes)
            w = np.zeros(self.nw) if w is None else np.asarray(w, float).reshape(self.nw)
            return np.asarray(self.block.update(t, self.kernel_state(x), u, p,
                                                self.kernel_noise(w)),
                              dtype=np.float64).reshape(x.shape)
        u, p = self._many(inputs, shapes)
        w = np.zeros((self.batch, self.nw)) if w is None else np.asarray(w, float)
        w = np.broadcast_to(w.reshape(self.batch, -1), (self.batch, self.nw))
        return calls.update(node, t, x.T, u, p, w.T, self.batch, self.x_shape, self.w_shape).T

    def feedthrough(self, t: float = 0.0, x=None, **inputs) -> dict[str, set[str]]:
        """Which inputs each output *actually* reads, found by perturbing them one by one."""
        base = self.outputs(t, x, **inputs)
        found = {o.name: set() for o in self.block.outputs}
        for name, value in inputs.items():
            for delta in (0.37, -1.91):
                moved = dict(inputs, **{name: np.asarray(value, float) + delta})
                for out, y in self.outputs(t, x, **moved).items():
                    if not np.allclose(y, base[out], rtol=0, atol=1e-14):
                        found[out].add(name)
        return found

    def declared_feedthrough(self) -> dict[str, set[str]]:
        """What the block declares each output reads (for these parameters)."""
        found = {o.name: set() for o in self.block.outputs}
        for values in self.values:
            for out, ins in self.block.feedthrough_for(values).items():
                found[out] |= set(ins)
        return found

    # ----- one block over time -----
    def simulate(
        self,
        duration: float,
        dt: float,
        integrator: str = "rk4",
        seed: int = 0,
        x0=None,
        **inputs: Callable[[float], Any] | Any,
    ) -> dict[str, np.ndarray]:
        """Run the block alone from ``x0``; inputs are constants or functions of t (s).

        Returns ``time`` (n+1,), each output (n+1, ...) and ``state`` (n+1, nx), with the
        batch axis after time when the harness is batched. The run driver and the
        interpreter run it (runtime/driver.py, runtime/scheduler.py): the block is a node
        named after its class, scenario ``b`` has the seed ``seed + b``, so its noise is
        what a diagram with that block name and seed draws. Non-finite values are kept.
        """
        blk = self.block
        given = {k: (f if callable(f) else (lambda t, v=f: v)) for k, f in inputs.items()}
        plan = self._plan(duration, dt, integrator, seed, x0, given)
        state = _HarnessState(plan, [given[i.name] for i in blk.inputs], self.batched)
        res = drive(plan, Interpreted(plan, state), (), RunOptions(on_nonfinite="mark"))
        result = dict(res.signals)
        if not self.batched:
            result = {key: v[:, 0] for key, v in result.items()}
        result["time"] = res.time
        return result

    def _plan(self, duration, dt, integrator, seed, x0, given) -> Plan:
        """Input nodes (one per port, fed by ``given``), the block, and a node whose output
        is the block's state, so that the driver logs it."""
        blk, batch = self.block, self.batch
        node, shapes = self._node({k: f(0.0) for k, f in given.items()})
        m = len(blk.inputs)
        none = np.zeros((batch, 0))
        x = blk.initial_state(self.arrays, batch)
        if x0 is not None:
            x = np.array(x0, dtype=np.float64).reshape(x.shape)
        period = blk.period_s(self.values[0])
        discrete = blk.rate.kind == "discrete"

        def aux(index, cls, shape):
            return Node(index, f"{blk.__name__}.{cls.outputs[0].name}", cls, cls.ParamTuple(),
                        {}, {}, (), CONTINUOUS if cls is _Given else DISCRETE, 1, False, none,
                        0, (tuple(shape),), (None,))

        nodes = [aux(i, _Given, shapes[p.name]) for i, p in enumerate(blk.inputs)]
        nodes.append(Node(m, blk.__name__, blk, blk.ParamTuple(*self.p), self.arrays,
                          self.values[0], tuple((i, 0) for i in range(m)),
                          DISCRETE if discrete else CONTINUOUS,
                          int(round(period / dt)) if discrete else 1, True, x, self.nw,
                          node.output_shapes, (None,) * len(blk.outputs)))
        nodes.append(aux(m + 1, _StateOf, (x.shape[1],)))
        logged = [LoggedSignal(o.name, m, j, s, None) for j, (o, s) in
                  enumerate(zip(blk.outputs, node.output_shapes, strict=True))]
        logged.append(LoggedSignal("state", m + 1, 0, (x.shape[1],), None))
        n = int(round(duration / dt))
        sim = Simulation(dt, duration, integrator, tuple(seed + b for b in range(batch)))
        diagram = SimpleNamespace(name=blk.__name__, file="<harness>", simulation=sim,
                                  batch=batch)
        return Plan(diagram, tuple(nodes), tuple(range(m + 2)), dt, n, 1, tuple(logged))


class _Given(Block):
    """A harness input: its output is the user's value at t (fed by _HarnessState)."""

    outputs = (Out("u"),)
    rate = Rate.continuous()


class _StateOf(Block):
    """The harnessed block's state as an output (fed by _HarnessState), to be logged."""

    outputs = (Out("state"),)


class _HarnessState(RunState):
    """The interpreter's run state with the harness's inputs and state probe."""

    def __init__(self, plan: Plan, given: list, batched: bool):
        super().__init__(plan)
        self.given, self.batched = given, batched
        self.block = len(given)

    def evaluate(self, n, t: float) -> None:
        i = n.index
        if i < self.block:
            v = np.asarray(self.given[i](t), dtype=np.float64)
            shape = n.output_shapes[0]
            v = np.broadcast_to(v if self.batched else v[None], (self.batch, *shape))
            self.outs[i] = [batch_last(v)]
        elif i > self.block:
            self.outs[i] = [self.xs[self.block]]
        else:
            super().evaluate(n, t)
