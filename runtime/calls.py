"""Calling block kernels on a batch: vectorised (one call) or scenario by scenario.

Inside the interpreter every value carries the batch as its LAST axis: a scalar signal is
(B,), a (3,) signal (3, B), a state (nx, B), a parameter of shape s (*s, B). A block with
``vectorized = True`` gets these arrays in one call; otherwise it is called once per
scenario with the batch index taken off (``[..., b]``), exactly as the compiled backend
calls it. A state declared with a shape (``StateVar(shape=...)``) and shaped draws
(``noise = ShapeOf(...)``) are passed in that shape (:func:`shaped`), as the ports are.
Results are brought back to the batch-last layout here, so blocks may return floats,
per-scenario arrays or batched arrays, whichever their math gives.
"""

from __future__ import annotations

import numpy as np


def batch_last(a: np.ndarray) -> np.ndarray:
    """(B, *shape) -> (*shape, B) view."""
    return np.moveaxis(a, 0, -1) if a.ndim > 1 else a


def batch_first(a: np.ndarray) -> np.ndarray:
    """(*shape, B) -> (B, *shape) view."""
    return np.moveaxis(a, -1, 0) if a.ndim > 1 else a


def _value(y, shape: tuple, batch: int) -> np.ndarray:
    """A kernel's output value as a (*shape, B) array."""
    arr = np.asarray(y, dtype=np.float64)
    if arr.shape == (*shape, batch):
        return arr
    if arr.shape == shape:  # the same for every scenario (e.g. a constant)
        return np.broadcast_to(arr[..., None], (*shape, batch))
    raise ValueError(f"output of shape {arr.shape}, expected {shape} or {(*shape, batch)}")


def _state(dx, nx: int, batch: int) -> np.ndarray:
    """A derivative or update result (tuple of scalars, or array) as an (nx, B) array."""
    if isinstance(dx, tuple):
        return np.stack([np.broadcast_to(np.asarray(e, dtype=np.float64), (batch,)) for e in dx]) \
            if dx else np.zeros((0, batch))
    arr = np.asarray(dx, dtype=np.float64)
    return arr if arr.shape == (nx, batch) else np.broadcast_to(arr.reshape(nx, -1), (nx, batch))


def _scenario(values, b: int):
    """Scenario b's values: floats for scalars (not 0-d views), arrays otherwise."""
    return [v[..., b] if v.ndim > 1 else float(v[b]) for v in values]


def shaped(v: np.ndarray, shape: tuple | None) -> np.ndarray:
    """A batch-last (n, B) block of values (a state, draws) as vectorised kernels see it:
    (*shape, B), so (B,) for shape (); unchanged for None (the flat (n,) convention)."""
    if shape is None or len(shape) == 1:
        return v
    return v[0] if shape == () else v.reshape(*shape, v.shape[-1])


def scenario_shaped(v: np.ndarray, b: int, shape: tuple | None):
    """Scenario b of a batch-last (n, B) block as the compiled loop passes it: a float for
    shape (), an array of ``shape`` (or flat (n,) for None) otherwise."""
    if shape == ():
        return float(v[0, b])
    row = v[..., b]
    return row if shape is None or len(shape) == 1 else row.reshape(shape)


def output(node, t: float, x, inputs: list, params: list, batch: int,
           shape: tuple | None = None) -> list[np.ndarray]:
    """Outputs (*shape, B) of ``node`` (graph.Node-like: block, output_shapes); ``shape`` is
    the state's kernel shape (runtime.shapes.state_shape), None for the flat state."""
    block = node.block
    if block.vectorized:
        ys = block.output(t, shaped(x, shape), block.InputTuple(*inputs),
                          block.ParamTuple(*params))
        return [_value(y, s, batch) for y, s in zip(ys, node.output_shapes, strict=True)]
    rows = [
        block.output(t, scenario_shaped(x, b, shape), block.InputTuple(*_scenario(inputs, b)),
                     block.ParamTuple(*_scenario(params, b)))
        for b in range(batch)
    ]
    return [np.stack([np.asarray(r[k], dtype=np.float64) for r in rows], axis=-1)
            for k in range(len(node.output_shapes))]


def derivative(node, t: float, x, inputs: list, params: list, batch: int,
               shape: tuple | None = None) -> np.ndarray:
    """dx/dt (nx, B)."""
    block, nx = node.block, x.shape[0]
    if block.vectorized:
        return _state(block.derivative(t, shaped(x, shape), block.InputTuple(*inputs),
                                       block.ParamTuple(*params)), nx, batch)
    return np.stack([
        np.asarray(block.derivative(t, scenario_shaped(x, b, shape),
                                    block.InputTuple(*_scenario(inputs, b)),
                                    block.ParamTuple(*_scenario(params, b))),
                   dtype=np.float64).reshape(nx)
        for b in range(batch)
    ], axis=-1)


def update(node, t: float, x, inputs: list, params: list, w, batch: int,
           shape: tuple | None = None, w_shape: tuple | None = None) -> np.ndarray:
    """The next discrete state (nx, B); ``w`` is (noise, B), ``w_shape`` the draws' kernel
    shape (runtime.shapes.noise_shape)."""
    block, nx = node.block, x.shape[0]
    if block.vectorized:
        return _state(block.update(t, shaped(x, shape), block.InputTuple(*inputs),
                                   block.ParamTuple(*params), shaped(w, w_shape)), nx, batch)
    return np.stack([
        np.asarray(block.update(t, scenario_shaped(x, b, shape),
                                block.InputTuple(*_scenario(inputs, b)),
                                block.ParamTuple(*_scenario(params, b)),
                                scenario_shaped(w, b, w_shape)),
                   dtype=np.float64).reshape(nx)
        for b in range(batch)
    ], axis=-1) if batch else np.zeros((nx, 0))
