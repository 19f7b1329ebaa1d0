"""The compiled backend: the whole time loop of a Plan fused into one numba function.

Design, in short:

* :mod:`acsflow.runtime.codegen` writes the source of a function that runs ticks
  ``[k0, k1)`` of ONE scenario with the interpreted scheduler's exact semantics, every
  signal a local float (or a small buffer for a vector port) and every state a small local
  array, calling each block's own kernels: the staticmethods the interpreter calls, njit'ed
  with ``inline='always'`` (the block math exists once). An outer ``numba.prange`` loop
  runs the scenarios of the batch in parallel (they are independent: deterministic).
* The source depends only on the plan's structure, so it is written to a cache directory
  (``$ACSFLOW_CACHE`` or ``~/.cache/acsflow``) under a hash of that source, of the block
  modules' source, of ``blocks.ops``, of this module and of the numba version. It is
  imported from there, so numba's ``cache=True`` keeps the machine code across processes.
  Parameter values, initial states and the batch size are run-time arguments and never
  trigger a recompile.
* Python drives the loop in chunks (~0.5 s of work): before each chunk it pre-draws every
  random node's noise, (B, hits, size), from the same :class:`NoiseStream` generators as
  the interpreter; after it, it reports non-finite outputs found at log ticks through the
  interpreter's own ``_check`` (stop or mark), flushes sinks, moves the progress bar and
  lets Ctrl-C through. States and held outputs are carried between chunks in (B, ...)
  arrays.
* :func:`register_ops` gives numba scalar and array implementations of
  :func:`acsflow.blocks.ops.where` / ``clip`` / ``reshape`` / ``vector`` (and of the
  generated code's helpers).
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
import time as _time

import numpy as np

from acsflow.runtime import checkpoint, codegen
from acsflow.runtime.graph import Plan
from acsflow.runtime.noise import NoiseStream
from acsflow.runtime.results import Results
from acsflow.runtime.scheduler import (
    RunOptions,
    _check,
    _flush,
    _meta,
    _progress,
    _Run,
    _truncate,
)

CHUNK_SECONDS = 0.5
"""Target wall time of one compiled chunk between returns to Python."""

_KERNELS: dict[tuple[type, str], object] = {}  # (block class, kernel name) -> dispatcher
_MODULES: dict[str, object] = {}  # structure hash -> imported generated module
_REGISTERED = False


# ----- helpers the generated source calls (numba implementations in register_ops) -----
def _scalar(v):
    """A kernel's value for a scalar port as a float (a float, int, bool or 0-d array)."""
    return float(np.asarray(v).reshape(-1)[0])


def _fill(dst, v):
    """Copy ``v`` (array, tuple or number) element by element into the buffer ``dst``."""
    dst.reshape(-1)[:] = np.asarray(v, dtype=np.float64).reshape(-1)


def _finite(v):
    """True when every element of ``v`` (float or array) is finite."""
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
    import math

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
    @overload(_fill)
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


def cache_dir() -> str:
    """Where generated sources (and numba's cache beside them) live."""
    root = os.environ.get("ACSFLOW_CACHE") or os.path.join(
        os.path.expanduser("~"), ".cache", "acsflow")
    return os.path.join(root, "compiled")


def kernel(block: type, name: str):
    """The numba dispatcher of ``block``'s kernel ``name`` (one per block class and kernel),
    inlined into the fused loop (``inline='always'``): the block's own function, no copy."""
    import numba

    if (block, name) not in _KERNELS:
        # error_model "numpy": x/0 gives inf or NaN as in the interpreter (no exception, and
        # no zero test in front of every division)
        _KERNELS[block, name] = numba.njit(inline="always", error_model="numpy")(
            getattr(block, name))
    return _KERNELS[block, name]


def _row(a: np.ndarray):
    """Scenario 0's value of a (B, ...) array as the fused loop indexes it (``A[b]``)."""
    return float(a[0]) if a.ndim == 1 else np.ascontiguousarray(a[0])


def _sample_args(plan: Plan, nd, name: str):
    """Arguments like the ones the fused loop passes to a kernel (for typing checks)."""
    shapes = [m.output_shapes for m in plan.nodes]
    u = nd.block.InputTuple(*[0.0 if shapes[s][k] == () else np.zeros(shapes[s][k])
                              for s, k in nd.inputs])
    p = nd.block.ParamTuple(*[_row(_c(nd.arrays[q.name])) for q in nd.block.params])
    args = [0.0, np.ascontiguousarray(nd.x0[0], dtype=np.float64), u, p]
    if name == "update":
        args.append(np.zeros(nd.noise))
    return args


def compiled_support(plan: Plan) -> list[str]:
    """Blocks (``path (Type): reason``) that keep ``plan`` off the compiled backend.

    A block is excluded when it declares ``compiled = False`` or when numba cannot type one
    of its kernels for one scenario's arguments (compiling them here is not wasted: the
    fused loop reuses the same dispatchers). Empty when the plan compiles. Skipped, apart
    from the declarations, when the plan's compiled loop is already in the cache.
    """
    problems = []
    integrator = plan.diagram.simulation.integrator
    if integrator not in codegen.INTEGRATORS:
        problems.append(f"integrator {integrator!r}")
    problems += [f"{nd.path} ({nd.block.__name__})" for nd in plan.nodes
                 if not nd.block.compiled]
    if problems or os.path.exists(_paths(plan)[1] + ".ok"):
        return problems
    try:
        import numba
    except ImportError:
        return ["numba is not installed"]
    register_ops()
    checked: dict[tuple, str | None] = {}
    for nd in plan.nodes:
        for name in codegen.kernels_used(nd):
            args = _sample_args(plan, nd, name)
            sig = tuple(numba.typeof(a) for a in args)
            if (nd.block, name, sig) not in checked:
                checked[nd.block, name, sig] = _typing_problem(kernel(nd.block, name), sig)
            if checked[nd.block, name, sig]:
                problems.append(f"{nd.path} ({nd.block.__name__}.{name}: "
                                f"{checked[nd.block, name, sig]})")
                break
    return problems


def _typing_problem(dispatcher, sig) -> str | None:
    try:
        dispatcher.compile(sig)
    except Exception as exc:  # noqa: BLE001 - any numba failure means "not compilable"
        first = next((ln for ln in str(exc).splitlines() if ln.strip()), type(exc).__name__)
        return " ".join(first.split())[:160]
    return None


def _structure_key(source: str, plan: Plan) -> str:
    """Hash of the generated source, the numba version and every module whose code ends up
    in the machine code (block modules, ops, this module's numba helpers)."""
    import numba

    h = hashlib.sha256(source.encode())
    h.update(numba.__version__.encode())
    modules = {nd.block.__module__ for nd in plan.nodes} | {"acsflow.blocks.ops", __name__}
    for module in sorted(modules):
        h.update(inspect.getsource(sys.modules[module]).encode())
    # The kernels themselves too: a block made at run time or a subclass that overrides a
    # kernel need not change its module's source.
    seen = set()
    for nd in plan.nodes:
        for name in codegen.kernels_used(nd):
            fn = getattr(nd.block, name)
            if fn not in seen:
                seen.add(fn)
                h.update(f"{nd.block.__qualname__}.{name}".encode())
                h.update(_code_text(fn).encode())
    from acsflow.blocks import ops

    for fn in ops.KERNEL_FUNCTIONS:  # helpers kernels may call, wherever they live
        h.update(f"{fn.__module__}.{fn.__qualname__}".encode())
        h.update(_code_text(fn).encode())
    return h.hexdigest()[:20]


def _code_text(fn) -> str:
    """A function's source, or (made at run time) its bytecode, constants and names."""
    try:
        return inspect.getsource(fn)
    except (OSError, TypeError):
        code = fn.__code__
        return f"{code.co_code.hex()}|{code.co_consts!r}|{code.co_names!r}"


def _paths(plan: Plan) -> tuple[str, str]:
    """(structure hash, path of the generated module without '.py')."""
    key = _structure_key(codegen.generate(plan), plan)
    return key, os.path.join(cache_dir(), f"plan_{key}")


def load(plan: Plan):
    """The generated module for ``plan`` (written to the cache if new), kernels injected."""
    import acsflow.blocks.ops  # noqa: F401 - hashed by _structure_key

    register_ops()
    key, base = _paths(plan)
    if key not in _MODULES:
        path = base + ".py"
        if not os.path.exists(path):
            os.makedirs(os.path.dirname(path), exist_ok=True)
            tmp = f"{path}.{os.getpid()}.tmp"
            with open(tmp, "w", encoding="utf-8") as fh:
                fh.write(codegen.generate(plan, key))
            os.replace(tmp, path)  # atomic: concurrent processes write the same text
        spec = importlib.util.spec_from_file_location(f"acsflow_plan_{key}", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module  # numba's cache finds the module's globals by name
        spec.loader.exec_module(module)
        _MODULES[key] = module
    module = _MODULES[key]
    for nd in plan.nodes:
        i = nd.index
        setattr(module, f"In_{i}", nd.block.InputTuple)
        setattr(module, f"Par_{i}", nd.block.ParamTuple)
        for name, short in (("output", "out"), ("derivative", "der"), ("update", "upd")):
            if name in codegen.kernels_used(nd):
                setattr(module, f"{short}_{i}", kernel(nd.block, name))
    return module, base


def _c(a) -> np.ndarray:
    """A writable, C-contiguous float64 copy (so that argument types never change)."""
    return np.array(a, dtype=np.float64, order="C", copy=True)


def _draw(stream: NoiseStream, hits: int) -> np.ndarray:
    """The next ``hits`` noise rows of every scenario, (B, hits, size): a generator's stream is
    the same however it is cut, so these are the rows NoiseStream.draw() would give in turn."""
    return np.stack([g.standard_normal(hits * stream.size).reshape(hits, stream.size)
                     for g in stream.gens]) if stream.gens else np.zeros((0, hits, stream.size))


class _View:
    """What scheduler._check reads (nodes, outputs batch-last, batch), built from failures."""

    first_nonfinite = _Run.first_nonfinite

    def __init__(self, plan: Plan, codes, scenarios, outs):
        self.nodes, self.batch = plan.nodes, plan.batch
        self.outs = [[np.zeros((*s, plan.batch)) for s in nd.output_shapes]
                     for nd in plan.nodes]
        for b in scenarios:
            i, j = codes[outs[b]]
            self.outs[i][j][..., b] = np.nan


def simulate_compiled(plan: Plan, sinks=(), options: RunOptions | None = None) -> Results:
    """Run ``plan`` with the fused compiled loop; same contract as scheduler.simulate.

    ``meta`` adds ``backend = "compiled"``, ``compile_time_s`` (first call: compile or cache
    load) and ``compile_cached`` (numba's on-disk cache served the machine code).
    """
    options = options or RunOptions()
    started = _time.perf_counter()
    module, base = load(plan)  # numba's import and typing checks count as compile time
    dt, n, every, batch = plan.dt, plan.n_steps, plan.log_every, plan.batch
    n_log = n // every + 1
    logs = {s.key: np.full((n_log, batch, *s.shape), np.nan) for s in plan.logged}
    meta = dict(_meta(plan), backend="compiled")
    results = Results(np.arange(n_log) * (every * dt), logs,
                      {s.key: s.unit for s in plan.logged}, meta)
    failed = np.zeros(batch, dtype=bool)
    fail_tick = np.full(batch, -1, dtype=np.int64)
    fail_out = np.full(batch, -1, dtype=np.int64)
    seeds = plan.diagram.simulation.seeds
    streams = {nd.index: NoiseStream(seeds, nd.path, nd.noise) for nd in plan.nodes
               if nd.block.rate.kind == "discrete" and nd.noise}
    draws_per_tick = sum(plan.nodes[i].noise / plan.nodes[i].every for i in streams)
    spec = codegen.arguments(plan)
    codes = codegen.output_codes(plan)
    carried = {}  # name -> array: parameters, states and outputs, (B, ...) each
    for a in spec:
        nd = plan.nodes[a.node]
        if a.kind == "param":
            carried[a.name] = _c(nd.arrays[a.item])
        elif a.kind == "state":
            carried[a.name] = _c(nd.x0)
        elif a.kind == "out":
            carried[a.name] = np.zeros((batch, *nd.output_shapes[a.item]))
    w_empty = np.zeros(0)
    stop = options.on_nonfinite != "mark"
    entry = module.run

    def call(k0, k1):
        last = min(k1, n)  # the final tick n makes no update
        args = []
        for a in spec:
            if a.kind == "noise":
                nd = plan.nodes[a.node]
                args.append(_draw(streams[a.node], codegen.noise_rows(nd.every, k0, last)))
            elif a.kind == "log":
                args.append(logs[plan.logged[a.node].key])
            else:
                args.append(carried[a.name])
        entry(k0, k1, n, dt, stop, failed, fail_tick, fail_out, w_empty, *args)

    def report(filled):
        """Non-finite outputs found in the last chunk, reported as the interpreter does."""
        for tick in sorted(set(fail_tick[fail_tick >= 0].tolist())):
            view = _View(plan, codes, np.flatnonzero(fail_tick == tick), fail_out)
            _check(view, failed, tick * dt, options, results, min(filled, tick // every + 1))
        fail_tick[:] = -1

    hits_before = _cache_hits(entry)
    call(0, 0)  # compiles, or loads numba's cache, for these argument types
    meta["compile_time_s"] = _time.perf_counter() - started
    meta["compile_cached"] = _cache_hits(entry) > hits_before
    open(base + ".ok", "a").close()  # compiled_support may skip the typing checks now

    # Noise is drawn per chunk: keep its buffers to ~16 MB.
    max_chunk = int(min(1e7, max(1000, 2e6 / max(draws_per_tick * batch, 1e-9))))
    chunk = options.chunk_steps or min(1000, max_chunk)
    bar = _progress(n, options.progress)
    k, filled = 0, 0
    ck = checkpoint.session(plan, "compiled", options)
    if ck is not None:  # states and held outputs change in place: a snapshot copies them
        run_state = {a.name: carried[a.name] for a in spec if a.kind in ("state", "out")}
        ck.attach(logs, meta)
        if ck.resume is not None:
            k, filled = ck.restore_compiled(run_state, streams, logs, failed, meta)
    try:
        while k <= n:
            if ck is not None:
                ck.mark_compiled(k, filled, failed, run_state, streams)  # a chunk boundary
            k1 = min(k + chunk, n + 1)
            t_chunk = _time.perf_counter()
            call(k, k1)
            filled = (k1 - 1) // every + 1  # rows whose ticks have all been computed
            report(filled)
            if bar is not None:
                bar.update(min(k1, n) - k)
            if not options.chunk_steps:  # aim at CHUNK_SECONDS of work per chunk
                rate = (k1 - k) / max(_time.perf_counter() - t_chunk, 1e-6)
                chunk = int(min(max(rate * CHUNK_SECONDS, 1000), max_chunk))
            k = k1
            _flush(sinks, results, filled)
    except KeyboardInterrupt:
        if ck is not None:
            ck.save_last("interrupted")
        meta["interrupted"] = True
        meta["interrupted_at_s"] = float(min(k, n) * dt)
        _truncate(results, filled)
    except BaseException:
        if ck is not None:
            ck.save_last("error")
        raise
    finally:
        if bar is not None:
            bar.close()
    meta["failed_scenarios"] = np.flatnonzero(failed).tolist()
    meta["wall_time_s"] = _time.perf_counter() - started
    _flush(sinks, results, len(results.time))
    for sink in sinks:
        sink.close(results)
    return results


def _cache_hits(dispatcher) -> int:
    return sum(dispatcher.stats.cache_hits.values())
