"""Fixtures for the block-family tests: numba scalar-mode checks and batch-vs-scenario checks.

Kernels are written for one scenario (see ``acsflow.blocks._core``). Two properties are
checked for every family:

* ``check_numba``: each kernel compiles with ``numba.njit`` when called as the compiled
  backend calls it (floats for scalar ports and parameters, 1-D arrays otherwise) and gives
  the Python result;
* ``check_batch``: a batched harness (the interpreter's calls: one vectorised call for the
  whole batch, or one call per scenario for ``vectorized = False`` blocks) equals separate
  single-scenario harnesses.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest
from numba import types
from numba.extending import overload

from acsflow.blocks import ops
from acsflow.runtime.harness import BlockHarness

_LOCAL_OPS = []  # set once the local fallback overloads are registered


def _scalars(*tys) -> bool:
    return all(isinstance(t, types.Number | types.Boolean) for t in tys)


def _register_local_ops() -> None:
    """Scalar numba implementations of ops.where / ops.clip (until the backend has them)."""
    if _LOCAL_OPS:
        return

    @overload(ops.where)
    def _where(condition, a, b):
        if _scalars(condition, a, b):
            return lambda condition, a, b: a if condition else b
        return None

    @overload(ops.clip)
    def _clip(value, low, high):
        if _scalars(value, low, high):
            return lambda value, low, high: min(max(value, low), high)
        return None

    _LOCAL_OPS.append(True)


@pytest.fixture(scope="session")
def numba_ops():
    """Make ops.where / ops.clip usable in njit code (the backend's registration if any)."""
    try:
        from acsflow.runtime import compiled
    except ImportError:  # pragma: no cover - the backend is being rewritten meanwhile
        compiled = None
    register = getattr(compiled, "register_ops", None)
    if callable(register):
        register()
    else:
        _register_local_ops()


def _plain(a):
    """A per-scenario value as the compiled backend passes it: float or array."""
    return float(a) if np.ndim(a) == 0 else np.ascontiguousarray(a, dtype=np.float64)


def scalar_args(block, params: dict, inputs: dict):
    """(harness, u, p) for one scenario, as the compiled backend calls the kernels."""
    h = BlockHarness(block, **params)
    shapes = h.input_shapes(inputs)
    u = block.InputTuple(*[
        _plain(np.broadcast_to(np.asarray(inputs[i.name], float), shapes[i.name]))
        for i in block.inputs
    ])
    p = block.ParamTuple(*[_plain(h.arrays[q.name][0]) for q in block.params])
    return h, u, p


def _kernels(block) -> list[str]:
    names = ["output"]
    if block.rate.kind == "continuous":
        names.append("derivative")
    if block.rate.kind == "discrete":
        names.append("update")
    return names


@pytest.fixture
def check_numba(numba_ops):
    """check(block, params, inputs, x=None, t=0.5, w=None): njit(kernel) == kernel."""

    def check(block, params, inputs, x=None, t=0.5, w=None):
        assert block.compiled, f"{block.__name__} is marked compiled = False"
        h, u, p = scalar_args(block, params, inputs)
        x = h.initial_state() if x is None else np.asarray(x, dtype=np.float64)
        w = np.zeros(h.nw) if w is None else np.asarray(w, dtype=np.float64)
        expected = h.outputs(t, x, **inputs)
        for name in _kernels(block):
            kernel = getattr(block, name)
            args = (t, h.kernel_state(x.copy()), u, p) + ((h.kernel_noise(w),)
                                                          if name == "update" else ())
            want = kernel(*args)
            got = numba.njit(kernel)(*args)
            if name == "output":
                assert len(got) == len(block.outputs)
                for o, a, b in zip(block.outputs, want, got, strict=True):
                    # scalar ports come back as floats, vector ports in the port's shape
                    assert np.shape(b) == expected[o.name].shape, (block.__name__, o.name)
                    np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
            else:
                np.testing.assert_array_equal(
                    np.asarray(want, dtype=np.float64).ravel(),
                    np.asarray(got, dtype=np.float64).ravel(),
                )

    return check


@pytest.fixture
def check_batch():
    """check(block, scenarios, inputs, x=None, t=0.5, w=None): batched == one by one.

    ``inputs``, ``x`` and ``w`` are lists with one entry per scenario.
    """

    def check(block, scenarios, inputs, x=None, t=0.5, w=None):
        assert len(scenarios) == len(inputs)
        hb = BlockHarness(block, scenarios=scenarios)
        names = [i.name for i in block.inputs]
        stacked = {k: np.stack([np.asarray(i[k], dtype=np.float64) for i in inputs])
                   for k in names}
        xb = hb.initial_state() if x is None else np.stack(
            [np.asarray(v, dtype=np.float64) for v in x])
        wb = None if w is None else np.stack([np.asarray(v, dtype=np.float64) for v in w])
        got = hb.outputs(t, xb, **stacked)
        dx = hb.derivative(t, xb, **stacked) if block.rate.kind == "continuous" else None
        nxt = hb.update(t, xb, wb, **stacked) if block.rate.kind == "discrete" else None
        for b, s in enumerate(scenarios):
            alone = BlockHarness(block, **s)
            want = alone.outputs(t, xb[b], **inputs[b])
            assert set(want) == set(got)
            for k, v in want.items():
                np.testing.assert_array_equal(got[k][b], v, err_msg=f"{block.__name__}.{k}")
            if dx is not None:
                np.testing.assert_array_equal(dx[b], alone.derivative(t, xb[b], **inputs[b]))
            if nxt is not None:
                wv = None if w is None else w[b]
                np.testing.assert_array_equal(nxt[b], alone.update(t, xb[b], wv, **inputs[b]))
        return got

    return check
