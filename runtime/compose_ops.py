"""The helpers only the composed loop calls (runtime/compose.py), in Python and for numba.

The structure functions see the flat per-scenario buffers through pointers (:func:`_carray`)
and their slices as constant-length views (:func:`_at`, :func:`_at2`); the glue calls them
by address (:func:`_call`). Each helper has a Python body (what it means; numba types the
calls against it) and a numba implementation (:func:`register_compose_ops`, after
:func:`acsflow.runtime.jitops.register_ops`).
"""

from __future__ import annotations

from acsflow.runtime.jitops import register_ops

_REGISTERED = False


def _carray(p, n):
    """The flat buffer at pointer ``p`` as an array of ``n`` float64 (or int64) values. In
    Python the caller passes the array itself."""
    return p


def _call(fn, t, k, sig, x, xd, q, nz, m, d):
    """Call subsystem function ``fn`` of the glue's table on the flat buffers. numba: ``fn``
    is a C function address (build.py makes each function a ``cfunc``) and the arrays go as
    their data pointers; the generated Python glue gets a table-lookup version instead."""
    raise RuntimeError("_call runs only inside a generated glue")


def _at(a, start, n):
    """The ``n`` elements of the 1-D buffer ``a`` from ``start`` (a view). numba: a view of
    constant length ``n`` (a literal), with no bounds clamping, so that loops over it unroll
    as over a buffer of the fused loop's own."""
    return a[start:start + n]


def _at2(a, start, n0, n1):
    """:func:`_at` as an (n0, n1) array (numba: constant shape, no reshape call)."""
    return a[start:start + n0 * n1].reshape((n0, n1))


CALL_ARRAYS = 7
"""Arrays after (fn, t, k) in a :func:`_call`: sig, x, xd, q, nz, m, d."""


def register_compose_ops() -> None:
    """Register the numba implementations of the helpers above (and jitops'). Idempotent."""
    global _REGISTERED
    register_ops()
    if _REGISTERED:
        return
    from numba import types
    from numba.extending import overload

    @overload(_carray)
    def _carray_nb(p, n):
        if isinstance(p, types.CPointer):
            import numba

            return lambda p, n: numba.carray(p, n)
        return None

    _register_call(types)
    _register_at(types)
    _REGISTERED = True


def _register_call(types) -> None:
    """numba typing and lowering of :func:`_call`: an indirect call of a C function
    ``void(double t, int64 k, double* sig, double* x, double* xd, double* q, double* nz,
    int64* m, double* d)`` at the address ``fn``, passing the arrays' data pointers."""
    from llvmlite import ir
    from numba.core.imputils import lower_builtin
    from numba.core.typing.templates import signature
    from numba.extending import type_callable
    from numba.np.arrayobj import make_array

    @type_callable(_call)
    def _call_type(context):
        def typer(fn, t, k, sig, x, xd, q, nz, m, d):
            arrays = (sig, x, xd, q, nz, m, d)
            if (isinstance(fn, types.Integer) and isinstance(k, types.Integer)
                    and isinstance(t, types.Float)
                    and all(isinstance(a, types.Array) for a in arrays)):
                return signature(types.none, fn, t, k, *arrays)
            return None
        return typer

    @lower_builtin(_call, types.Integer, types.Float, types.Integer,
                   *([types.Array] * CALL_ARRAYS))
    def _call_lower(context, builder, sig, args):
        ptrs = [make_array(ty)(context, builder, v).data
                for ty, v in zip(sig.args[3:], args[3:], strict=True)]
        t = context.cast(builder, args[1], sig.args[1], types.float64)
        k = context.cast(builder, args[2], sig.args[2], types.int64)
        fnty = ir.FunctionType(ir.VoidType(), [ir.DoubleType(), ir.IntType(64)]
                               + [p.type for p in ptrs])
        fn = context.cast(builder, args[0], sig.args[0], types.int64)
        builder.call(builder.inttoptr(fn, fnty.as_pointer()), [t, k, *ptrs])
        return context.get_dummy_value()


def _register_at(types) -> None:
    """numba lowering of :func:`_at`: an array struct over ``a``'s data from ``start``,
    shape ``(n,)`` from the literal ``n``, sharing ``a``'s meminfo."""
    from numba.core import cgutils
    from numba.extending import intrinsic, overload
    from numba.np.arrayobj import make_array, populate_array

    @intrinsic
    def view(typingctx, a, start, n):
        if not (isinstance(a, types.Array) and a.ndim == 1 and isinstance(n, types.IntegerLiteral)):
            return None
        size = n.literal_value
        arrty = types.Array(a.dtype, 1, "C", readonly=not a.mutable)

        def codegen(context, builder, sig, args):
            src = make_array(a)(context, builder, args[0])
            first = context.cast(builder, args[1], sig.args[1], types.intp)
            out = make_array(arrty)(context, builder)
            itemsize = context.get_constant(types.intp, context.get_abi_sizeof(
                context.get_data_type(a.dtype)))
            populate_array(out, data=cgutils.gep_inbounds(builder, src.data, first),
                           shape=[context.get_constant(types.intp, size)],
                           strides=[itemsize], itemsize=itemsize, meminfo=src.meminfo)
            return out._getvalue()
        return arrty(a, start, n), codegen

    @overload(_at, prefer_literal=True)
    def _at_nb(a, start, n):
        if isinstance(n, types.IntegerLiteral):
            return lambda a, start, n: view(a, start, n)
        return None

    @intrinsic
    def view2(typingctx, a, start, n0, n1):
        if not (isinstance(a, types.Array) and a.ndim == 1 and isinstance(n0, types.IntegerLiteral)
                and isinstance(n1, types.IntegerLiteral)):
            return None
        rows, cols = n0.literal_value, n1.literal_value
        arrty = types.Array(a.dtype, 2, "C", readonly=not a.mutable)

        def codegen(context, builder, sig, args):
            src = make_array(a)(context, builder, args[0])
            first = context.cast(builder, args[1], sig.args[1], types.intp)
            out = make_array(arrty)(context, builder)
            item = context.get_abi_sizeof(context.get_data_type(a.dtype))
            const = lambda v: context.get_constant(types.intp, v)  # noqa: E731
            populate_array(out, data=cgutils.gep_inbounds(builder, src.data, first),
                           shape=[const(rows), const(cols)], strides=[const(cols * item),
                                                                      const(item)],
                           itemsize=const(item), meminfo=src.meminfo)
            return out._getvalue()
        return arrty(a, start, n0, n1), codegen

    @overload(_at2, prefer_literal=True)
    def _at2_nb(a, start, n0, n1):
        if isinstance(n0, types.IntegerLiteral) and isinstance(n1, types.IntegerLiteral):
            return lambda a, start, n0, n1: view2(a, start, n0, n1)
        return None
