"""The helpers generated loops call, in Python and (:func:`register_ops`) for numba.

The same generated source runs as plain Python (the fast-start tier of runtime/build.py)
and as one numba function, so each helper has a Python body (used as is) and a numba
implementation. :func:`register_ops` also gives numba scalar and array implementations of
:func:`acsflow.blocks.ops.where` / ``clip`` / ``vector``.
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
    """Register numba implementations of ``blocks.ops.where``/``clip``/``vector``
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

    _register_fill(types)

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


def _fill_general(types, dst, v):
    """The Python implementation numba compiles for ``_fill(dst, v)`` outside the inlined
    cases of :func:`_register_fill`, or None (not typed)."""
    if isinstance(v, types.Number | types.Boolean):
        def fill_number(dst, v):
            dst.reshape(-1)[0] = v
        return fill_number
    if isinstance(v, types.Array):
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
        def fill_unituple(dst, v):
            flat = dst.reshape(-1)
            for j in range(len(v)):
                flat[j] = v[j]
        return fill_unituple
    if isinstance(v, types.BaseTuple):
        from numba import literal_unroll

        def fill_tuple(dst, v):
            flat = dst.reshape(-1)
            j = 0
            for e in literal_unroll(v):
                flat[j] = e
                j += 1
        return fill_tuple
    return None


def _register_fill(types) -> None:
    """numba typing and lowering of :func:`_fill`, emitted in place (no call): into a 1-D
    buffer, a number, a tuple of numbers (unrolled) or a 1-D array (a loop) is copied
    element by element. Measured on the three-axis loop: about 100 ns/step against a
    called copy, and none of the compile time that numba's IR inlining of an overload
    (``inline='always'``) costs (+40 s of CPU). Other cases (an n-d port) call the
    implementation of :func:`_fill_general`."""
    from numba.core import cgutils
    from numba.core.imputils import lower_builtin
    from numba.core.typing.templates import signature
    from numba.extending import type_callable
    from numba.np.arrayobj import make_array

    def numeric(t):
        return isinstance(t, types.Number | types.Boolean)

    def inlined(dst, v):
        if not (isinstance(dst, types.Array) and dst.ndim == 1 and dst.layout == "C"):
            return False
        if isinstance(v, types.BaseTuple):
            return len(v) > 0 and all(numeric(e) for e in v)
        return numeric(v) or (isinstance(v, types.Array) and v.ndim == 1)

    @type_callable(_fill)
    def _fill_type(context):
        def typer(dst, v):
            if isinstance(dst, types.Array) and (inlined(dst, v) or
                                                 _fill_general(types, dst, v)):
                return signature(types.none, dst, v)
            return None
        return typer

    @lower_builtin(_fill, types.Array, types.Any)
    def _fill_lower(context, builder, sig, args):
        dst_t, v_t = sig.args
        if not inlined(dst_t, v_t):
            impl = _fill_general(types, dst_t, v_t)
            context.compile_internal(builder, impl, sig, args)
            return context.get_dummy_value()
        dst = make_array(dst_t)(context, builder, args[0])
        value = args[1]

        def store(j, item, item_t):
            ptr = cgutils.gep_inbounds(builder, dst.data, j)
            builder.store(context.cast(builder, item, item_t, dst_t.dtype), ptr)

        if numeric(v_t):
            store(0, value, v_t)
        elif isinstance(v_t, types.BaseTuple):
            for j, item_t in enumerate(v_t):
                store(j, builder.extract_value(value, j), item_t)
        else:
            src = make_array(v_t)(context, builder, value)
            n = cgutils.unpack_tuple(builder, dst.shape)[0]
            with cgutils.for_range(builder, n) as loop:
                ptr = cgutils.get_item_pointer2(
                    context, builder, src.data, cgutils.unpack_tuple(builder, src.shape),
                    cgutils.unpack_tuple(builder, src.strides), v_t.layout, [loop.index])
                item = builder.load(ptr)
                builder.store(context.cast(builder, item, v_t.dtype, dst_t.dtype),
                              cgutils.gep_inbounds(builder, dst.data, loop.index))
        return context.get_dummy_value()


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
            with builder.goto_entry_block():
                slot = builder.alloca(ir.ArrayType(double, max(size, 1)))
            # zeroed by memset where it is made: a store of a zero [n x double] aggregate
            # (cgutils.alloca_once's zfill) costs LLVM's InstCombine superlinear time in n
            # (measured: F1's composed glue, whose xd has 7458, 6.1 s of CPU -> 1.7 s)
            cgutils.memset(builder, slot, context.get_constant(types.intp, 8 * max(size, 1)), 0)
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
