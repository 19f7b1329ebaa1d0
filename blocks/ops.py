"""Elementwise helpers that work on floats and on arrays alike (see ``_core``'s batch axis).

``numpy.where`` and ``numpy.clip`` return 0-d arrays for scalar arguments and numba does not
type ``clip`` on scalars, so kernels use these instead. The compiled backend registers numba
implementations for scalar arguments (``acsflow.runtime.compiled``); with numpy they are
plain ``numpy`` calls.
"""

from __future__ import annotations

import numpy as np


def where(condition, a, b):
    """``a`` where ``condition`` holds, else ``b`` (elementwise)."""
    return np.where(condition, a, b)


def clip(value, low, high):
    """``value`` limited to [low, high] (elementwise); NaN passes through."""
    return np.minimum(np.maximum(value, low), high)
