"""The helpers generated loops call, in Python and (:func:`register_ops`) for numba.

The same generated source runs as plain Python (the fast-start tier of runtime/build.py)
and as one numba function, so each helper has a Python body (used as is) and a numba
implementation. :func:`register_ops` also gives numba scalar and array implementations of
:func:`acsflow.blocks.ops.where` / ``clip`` / ``reshape`` / ``vector``.
"""

from __future__ import annotations

import math

import numpy as np

_REGISTERED = False


def _scalar(v):
    """A kernel's value for a scalar port as a float (a float, int, bool or 0-d array)."""
    if isinstance(v, float):  # np.float64 in Python too: x/0 gives inf, not an exception
        return np.float64(v)
    return np.float64(np.asarray(v).reshape(-1)[0])


def _fill(dst, v):
    """Copy ``v`` (array, tuple or number) element by element into the buffer ``dst``."""
    dst.reshape(-1)[:] = np.asarray(v, dtype=np.float64).reshape(-1)


def _finite(v):
    """True when every element of ``v`` (float or array) is finite."""
    if isinstance(v, float):
        return math.isfinite(v)
    return bool(np.all(np.isfinite(v)))


def _buffer(n):
    """A zeroed (n,) float64 work buffer (``n`` a constant). In the fused loop it lives on
    the stack (register_ops): no allocation, and no atomic reference counting of the
    buffer or of its views (it has no meminfo), which measured about a third of the
    three-axis loop's time with heap buffers."""
    return np.zeros(n)


def register_ops() -> None:
    """Register numba implementations of ``blocks.ops.where``/``clip``/``reshape``/``vector``
    and of the helpers above, for scalar and for array arguments. Idempotent; called before
    compiling."""
    global _REGISTERED
    _register_kernel_functions()
    if _REGISTERED:
        return
    from numba import types
    from numba.extending import overload

    from acsflow.blocks import ops

    def scalar(*tys):
        return all(isinstance(t, types.Number | types.Boolean) for t in tys)

    @overload(ops.where)
    def _where(condition, a, b):
        if scalar(condition, a, b):
            def where_scalar(condition, a, b):
                if condition:
                    return a
                return b
            return where_scalar
        return lambda condition, a, b: np.where(condition, a, b)

    @overload(ops.clip)
    def _clip(value, low, high):
        if scalar(value, low, high):
            return lambda value, low, high: min(max(value, low), high)
        return lambda value, low, high: np.minimum(np.maximum(value, low), high)

    @overload(ops.reshape)
    def _reshape(a, shape):
        if (isinstance(a, types.Array) and a.ndim == 1 and a.layout == "C"
                and isinstance(shape, types.UniTuple) and shape.count == 1):
            def same_shape(a, shape):
                if shape[0] != a.shape[0]:
                    raise ValueError("reshape: the sizes differ")
                return a
            return same_shape
        return lambda a, shape: a.reshape(shape)

    @overload(ops.vector)
    def _vector(a, b, c):
        if scalar(a, b, c):
            return lambda a, b, c: (float(a), float(b), float(c))
        return None

    @overload(_scalar)
    def _scalar_nb(v):
        if scalar(v):
            return lambda v: float(v)
        if isinstance(v, types.Array):
            if v.ndim == 0:
                return lambda v: float(v[()])
            return lambda v: float(v.flat[0])
        return None

    # No reshape for a 1-D buffer (every state and most ports): numba's reshape calls a C
    # helper, which measured about half of the single-axis loop's time when _fill used it.
    @overload(_fill, inline="always")
    def _fill_nb(dst, v):
        if scalar(v):
            if dst.ndim == 1:
                def fill_number_vector(dst, v):
                    dst[0] = v
                return fill_number_vector

            def fill_number(dst, v):
                dst.reshape(-1)[0] = v
            return fill_number
        if isinstance(v, types.Array):
            if v.ndim == 1 and dst.ndim == 1:
                def fill_vector(dst, v):
                    for j in range(dst.shape[0]):
                        dst[j] = v[j]
                return fill_vector

            def fill_array(dst, v):
                flat = dst.reshape(-1)
                j = 0
                for e in np.nditer(v):
                    flat[j] = e.item()
                    j += 1
            return fill_array
        if isinstance(v, types.BaseTuple) and len(v) == 0:
            return lambda dst, v: None
        if isinstance(v, types.UniTuple):
            if dst.ndim == 1:
                def fill_unituple_vector(dst, v):
                    for j in range(len(v)):
                        dst[j] = v[j]
                return fill_unituple_vector

            def fill_unituple(dst, v):
                flat = dst.reshape(-1)
                for j in range(len(v)):
                    flat[j] = v[j]
            return fill_unituple
        if isinstance(v, types.BaseTuple):
            from numba import literal_unroll

            if dst.ndim == 1:
                def fill_tuple_vector(dst, v):
                    j = 0
                    for e in literal_unroll(v):
                        dst[j] = e
                        j += 1
                return fill_tuple_vector

            def fill_tuple(dst, v):
                flat = dst.reshape(-1)
                j = 0
                for e in literal_unroll(v):
                    flat[j] = e
                    j += 1
            return fill_tuple
        return None

    @overload(_finite)
    def _finite_nb(v):
        if scalar(v):
            return lambda v: math.isfinite(v)
        if isinstance(v, types.Array):
            def finite_array(v):
                for e in np.nditer(v):
                    if not math.isfinite(e.item()):
                        return False
                return True
            return finite_array
        return None

    _register_buffer(overload, types)
    _REGISTERED = True


_JITABLE: set = set()


def _register_kernel_functions() -> None:
    """Make every ``blocks.ops.kernel_function`` callable from compiled kernels (also those
    of block modules imported after the first compile)."""
    from numba.extending import register_jitable

    from acsflow.blocks import ops

    for fn in ops.KERNEL_FUNCTIONS:
        if fn not in _JITABLE:
            register_jitable(fn)
            _JITABLE.add(fn)


def _register_buffer(overload, types) -> None:
    """numba implementation of :func:`_buffer`: an array over a zeroed stack slot of the
    calling function (``inline='always'``, so the slot belongs to the fused loop's frame,
    which outlives every use: the buffers never leave it but by copy)."""
    from llvmlite import ir
    from numba.core import cgutils
    from numba.extending import intrinsic
    from numba.np.arrayobj import make_array, populate_array

    @intrinsic
    def stack(typingctx, n):
        if not isinstance(n, types.IntegerLiteral):
            return None
        size = n.literal_value
        arrty = types.Array(types.float64, 1, "C")

        def codegen(context, builder, sig, args):
            double = context.get_value_type(types.float64)
            slot = cgutils.alloca_once(builder, ir.ArrayType(double, max(size, 1)), zfill=True)
            ary = make_array(arrty)(context, builder)
            itemsize = context.get_constant(types.intp, 8)
            populate_array(ary, data=cgutils.gep_inbounds(builder, slot, 0, 0),
                           shape=[context.get_constant(types.intp, size)],
                           strides=[itemsize], itemsize=itemsize, meminfo=None)
            return ary._getvalue()
        return arrty(n), codegen

    @overload(_buffer, inline="always", prefer_literal=True)
    def _buffer_nb(n):
        if isinstance(n, types.IntegerLiteral):
            return lambda n: stack(n)
        return None
