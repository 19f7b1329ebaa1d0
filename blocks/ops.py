"""Elementwise helpers that work on floats and on arrays alike (see ``_core``'s batch axis).

``numpy.where`` and ``numpy.clip`` return 0-d arrays for scalar arguments and numba does not
type ``clip`` on scalars, so kernels use these instead. The compiled backend registers numba
implementations for scalar arguments (``acsflow.runtime.compiled``); with numpy they are
plain ``numpy`` calls. ``vector`` exists for the compiled loop's speed: there ``vector`` of
floats is a tuple that the loop copies into the port's buffer (no allocation), so use it
only for a value that the kernel returns as an output port. Kernels never reshape: the
runtime passes ports, shaped states and shaped draws in their declared shapes.
"""

from __future__ import annotations

import numpy as np

_FLOATS = (float, np.float64)
_BOOLS = (bool, np.bool_)


def where(condition, a, b):
    """``a`` where ``condition`` holds, else ``b`` (elementwise). On one bool and two floats
    (the compiled loop run by Python) without numpy's array call: the same float64."""
    if type(condition) in _BOOLS and type(a) in _FLOATS and type(b) in _FLOATS:
        return np.float64(a if condition else b)
    return np.where(condition, a, b)


def clip(value, low, high):
    """``value`` limited to [low, high] (elementwise); NaN passes through. On floats, the
    comparisons of numpy's scalar ``maximum``/``minimum`` (the same float64, -0.0 and NaN
    alike) without the ufunc calls."""
    if type(value) in _FLOATS and type(low) in _FLOATS and type(high) in _FLOATS:
        v = value if (value > low or value != value) else low
        return np.float64(v if (v < high or v != v) else high)
    return np.minimum(np.maximum(value, low), high)


def vector(a, b, c):
    """The 3-vector (a, b, c): floats -> (3,), (B,) arrays -> (3, B) (the batch stays last).
    Only for returning as an output port (compiled, it is a tuple of floats)."""
    return np.array([a, b, c])


KERNEL_FUNCTIONS: list = []
"""Plain numeric functions that kernels may call (see :func:`kernel_function`)."""


def kernel_function(fn):
    """Mark ``fn`` (plain numpy arithmetic, no Python objects) as callable from kernels.

    With numpy it is an ordinary function; the compiled backend compiles it together with
    the kernels that call it (numba ``register_jitable``), so one formula serves blocks,
    studies and tools alike."""
    KERNEL_FUNCTIONS.append(fn)
    return fn
