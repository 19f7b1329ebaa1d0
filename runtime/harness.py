"""Unit-testing one block in isolation (the library's blocks and users' own).

    h = BlockHarness(Gain, k=2.0)
    h.outputs(u=3.0)["y"]                    # -> 6.0
    h.simulate(10.0, dt=0.01, u=lambda t: 1) # one block alone over time

Inputs and results are unbatched (one scenario) unless the harness is built with
``scenarios=[{...}, ...]``, in which case every input and result has a leading batch axis.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from acsflow.blocks._core import Block
from acsflow.runtime.integrators import INTEGRATORS
from acsflow.runtime.params import batch_params, resolve_params
from acsflow.runtime.shapes import declared_shape


class BlockHarness:
    """Evaluate one block's kernels with fixed inputs, state and parameters."""

    def __init__(self, block: type[Block], scenarios: list[dict] | None = None, **params: Any):
        self.block = block
        self.batched = scenarios is not None
        scenarios = scenarios if scenarios is not None else [params]
        self.values = [resolve_params(block, s) for s in scenarios]
        self.batch = len(self.values)
        self.p, self.arrays = batch_params(block, self.values)

    # ----- conversion between the user's view and the kernels' batched arrays -----
    def _in(self, value, shape) -> np.ndarray:
        arr = np.asarray(value, dtype=np.float64)
        if self.batched:
            return np.ascontiguousarray(np.broadcast_to(arr, (self.batch, *arr.shape[1:])))
        return np.ascontiguousarray(np.broadcast_to(arr, shape).reshape(1, *shape))

    def _out(self, arr):
        arr = np.asarray(arr)
        return arr if self.batched else arr[0]

    def input_shapes(self, inputs: dict[str, Any]) -> dict[str, tuple]:
        """Input shapes: declared, or taken from the given values for ``like:`` ports."""
        shapes: dict[str, tuple] = {}
        for _ in range(2):  # ``like:`` chains are at most one hop long in practice
            for i in self.block.inputs:
                shape = declared_shape(i.shape, self.values[0], shapes)
                if shape is None and i.name in inputs:
                    given = np.shape(inputs[i.name])
                    shape = given[1:] if self.batched else given
                if shape is not None:
                    shapes[i.name] = tuple(shape)
        return shapes

    def _inputs(self, inputs: dict[str, Any]):
        names = [i.name for i in self.block.inputs]
        unknown = set(inputs) - set(names)
        missing = set(names) - set(inputs)
        if unknown or missing:
            raise ValueError(f"{self.block.__name__}: inputs must be exactly {names}")
        shapes = self.input_shapes(inputs)
        return self.block.InputTuple(**{n: self._in(inputs[n], shapes[n]) for n in names})

    def initial_state(self) -> np.ndarray:
        return self._out(self.block.initial_state(self.arrays, self.batch))

    def _state(self, x):
        if x is None:
            return self.block.initial_state(self.arrays, self.batch)
        x = np.asarray(x, dtype=np.float64)
        return x.copy() if self.batched else x.reshape(1, -1).copy()

    # ----- kernels -----
    def outputs(self, t: float = 0.0, x=None, **inputs) -> dict[str, np.ndarray]:
        """Output values at (t, x, inputs) by port name."""
        ys = self.block.output(t, self._state(x), self._inputs(inputs), self.p)
        return {o.name: self._out(y) for o, y in zip(self.block.outputs, ys, strict=True)}

    def derivative(self, t: float = 0.0, x=None, **inputs) -> np.ndarray:
        """dx/dt of a continuous block."""
        return self._out(self.block.derivative(t, self._state(x), self._inputs(inputs), self.p))

    def update(self, t: float = 0.0, x=None, w=None, **inputs) -> np.ndarray:
        """The next state of a discrete block; ``w`` are its standard-normal draws."""
        nw = self.block.noise_size(self.values[0])
        w = np.zeros((self.batch, nw)) if w is None else self._in(w, (nw,))
        return self._out(self.block.update(t, self._state(x), self._inputs(inputs), self.p, w))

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
        """Declared feedthrough for these parameters (union over the scenarios)."""
        found = {o.name: set() for o in self.block.outputs}
        for values in self.values:
            for name, ins in self.block.feedthrough_for(values).items():
                found[name] |= set(ins)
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
        batch axis after time when the harness is batched.
        """
        blk = self.block
        n = int(round(duration / dt))
        period = blk.period_s(self.values[0])
        every = 1 if period is None else int(round(period / dt))
        rng = [np.random.default_rng([seed, b]) for b in range(self.batch)]
        nw = blk.noise_size(self.values[0])
        method = INTEGRATORS[integrator]

        def u_at(t):
            return {k: (f(t) if callable(f) else f) for k, f in inputs.items()}

        x = self._state(x0)
        log: dict[str, list] = {o.name: [] for o in blk.outputs}
        log["state"] = []
        held = None
        for k in range(n + 1):
            t = k * dt
            u = self._inputs(u_at(t))
            if blk.rate.kind != "discrete" or k % every == 0 or held is None:
                held = blk.output(t, x, u, self.p)
            for o, y in zip(blk.outputs, held, strict=True):
                log[o.name].append(np.array(y))
            log["state"].append(x.copy())
            if k == n:
                break
            if blk.rate.kind == "continuous":
                def f(tt, xs):
                    return [blk.derivative(tt, xs[0], self._inputs(u_at(tt)), self.p)]
                x = method.step(f, t, [x], dt)[0]
            elif blk.rate.kind == "discrete" and k % every == 0:
                w = np.stack([g.standard_normal(nw) for g in rng])
                x = blk.update(t, x, u, self.p, w)
        result = {key: np.stack(v) for key, v in log.items()}
        if not self.batched:
            result = {key: v[:, 0] for key, v in result.items()}
        result["time"] = np.arange(n + 1) * dt
        return result
