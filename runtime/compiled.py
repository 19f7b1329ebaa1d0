"""The compiled backend: the whole time loop of a Plan fused into one numba function.

Design, in short:

* :mod:`acsflow.runtime.codegen` writes the source of one function that runs ticks
  ``[k0, k1)`` with the interpreted scheduler's exact semantics, calling each block's own
  kernels (the staticmethods the interpreter calls, wrapped by ``numba.njit``; the block
  math exists once).
* The source depends only on the plan's structure, so it is written to a cache directory
  (``$ACSFLOW_CACHE`` or ``~/.cache/acsflow``) under a hash of that source, of the block
  modules' source and of the numba version. It is imported from there, so numba's
  ``cache=True`` keeps the machine code across processes. Parameter values, initial
  states and the batch size are run-time arguments and never trigger a recompile.
* Python drives the loop in chunks (~0.5 s of work): before each chunk it pre-draws every
  random node's noise from the same :class:`NoiseStream` generators as the interpreter;
  after it, it flushes sinks, moves the progress bar and lets Ctrl-C through. A non-finite
  output at a log tick returns early and is reported by the interpreter's own code.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
import time as _time

import numpy as np

from acsflow.runtime import codegen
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


def cache_dir() -> str:
    """Where generated sources (and numba's cache beside them) live."""
    root = os.environ.get("ACSFLOW_CACHE") or os.path.join(
        os.path.expanduser("~"), ".cache", "acsflow")
    return os.path.join(root, "compiled")


def kernel(block: type, name: str):
    """The numba dispatcher of ``block``'s kernel ``name`` (one per block class and kernel)."""
    import numba

    if (block, name) not in _KERNELS:
        _KERNELS[block, name] = numba.njit(getattr(block, name))
    return _KERNELS[block, name]


def _kernels_used(nd) -> list[str]:
    names = ["output"] if nd.block.outputs else []
    if nd.block.rate.kind == "continuous" and nd.x0.shape[1] > 0:
        names.append("derivative")
    if nd.block.rate.kind == "discrete":
        names.append("update")
    return names


def _sample_args(plan: Plan, nd, name: str):
    """Arguments like the ones the fused loop passes to a kernel (for typing checks)."""
    zeros = [tuple(np.zeros((plan.batch, *s)) for s in m.output_shapes) for m in plan.nodes]
    u = nd.block.InputTuple(*[zeros[s][k] for s, k in nd.inputs])
    args = [0.0, nd.x0.copy(), u, nd.params]
    if name == "update":
        args.append(np.zeros((plan.batch, nd.noise)))
    return args


def compiled_support(plan: Plan) -> list[str]:
    """Blocks (``path (Type): reason``) that keep ``plan`` off the compiled backend.

    A block is excluded when it declares ``compiled = False`` or when numba cannot type one
    of its kernels for the plan's arguments (compiling them here is not wasted: the fused
    loop reuses the same dispatchers). Empty when the plan compiles. Skipped, apart from
    the declarations, when the plan's compiled loop is already in the cache.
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
    checked: dict[tuple, str | None] = {}
    for nd in plan.nodes:
        for name in _kernels_used(nd):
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
    import numba

    h = hashlib.sha256(source.encode())
    h.update(numba.__version__.encode())
    for module in sorted({nd.block.__module__ for nd in plan.nodes}):
        h.update(inspect.getsource(sys.modules[module]).encode())
    return h.hexdigest()[:20]


def _paths(plan: Plan) -> tuple[str, str]:
    """(structure hash, path of the generated module without '.py')."""
    key = _structure_key(codegen.generate(plan), plan)
    return key, os.path.join(cache_dir(), f"{_safe(plan.diagram.name)}_{key}")


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name)[:40] or "plan"


def load(plan: Plan):
    """The generated module for ``plan`` (written to the cache if new), kernels injected."""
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
            if name in _kernels_used(nd):
                setattr(module, f"{short}_{i}", kernel(nd.block, name))
    return module, base


class _Draws:
    """Pre-drawn noise rows (hits, B, size) of one random node, from its NoiseStream."""

    def __init__(self, stream: NoiseStream):
        self.gens, self.size = stream.gens, stream.size
        self.rows = np.zeros((0, len(self.gens), self.size))

    def ensure(self, hits: int) -> np.ndarray:
        """At least ``hits`` rows ready (a generator's stream is the same however it is cut,
        so these are the rows NoiseStream.draw() would return one by one)."""
        more = hits - self.rows.shape[0]
        if more > 0:
            new = np.stack([g.standard_normal(more * self.size).reshape(more, self.size)
                            for g in self.gens], axis=1)
            self.rows = np.ascontiguousarray(np.concatenate([self.rows, new]))
        return self.rows

    def consume(self, hits: int) -> None:
        self.rows = np.ascontiguousarray(self.rows[hits:])


def _hits(every: int, a: int, b: int) -> int:
    """Number of ticks k in [a, b) with k % every == 0."""
    return max(0, -(-b // every) - -(-a // every))


class _View:
    """What scheduler._check reads (nodes and their current outputs), over our buffers."""

    def __init__(self, plan, outs):
        self.nodes, self.outs = plan.nodes, outs

    first_nonfinite = _Run.first_nonfinite


def simulate_compiled(plan: Plan, sinks=(), options: RunOptions | None = None) -> Results:
    """Run ``plan`` with the fused compiled loop; same contract as scheduler.simulate.

    ``meta`` adds ``backend = "compiled"``, ``compile_time_s`` (first call: compile or cache
    load) and ``compile_cached`` (numba's on-disk cache served the machine code).
    """
    options = options or RunOptions()
    started = _time.perf_counter()
    module, base = load(plan)
    dt, n, every, batch = plan.dt, plan.n_steps, plan.log_every, plan.batch
    n_log = n // every + 1
    logs = {s.key: np.full((n_log, batch, *s.shape), np.nan) for s in plan.logged}
    meta = dict(_meta(plan), backend="compiled")
    results = Results(np.arange(n_log) * (every * dt), logs,
                      {s.key: s.unit for s in plan.logged}, meta)
    failed = np.zeros(batch, dtype=bool)
    xs = {nd.index: np.ascontiguousarray(nd.x0, dtype=np.float64).copy() for nd in plan.nodes}
    outs = [tuple(np.zeros((batch, *s)) for s in nd.output_shapes) for nd in plan.nodes]
    seeds = plan.diagram.simulation.seeds
    draws = {nd.index: _Draws(NoiseStream(seeds, nd.path, nd.noise)) for nd in plan.nodes
             if nd.block.rate.kind == "discrete" and nd.noise}
    spec = codegen.arguments(plan)
    w_empty = np.zeros((batch, 0))

    def call(k0, k1, resume):
        stop = min(k1, n)  # the final tick n makes no update
        args = []
        for a in spec:
            nd = plan.nodes[a.node] if a.kind != "log" else None
            if a.kind == "param":
                args.append(nd.arrays[a.item])
            elif a.kind == "state":
                args.append(xs[a.node])
            elif a.kind == "out":
                args.append(outs[a.node][a.item])
            elif a.kind == "noise":
                args.append(draws[a.node].ensure(_hits(nd.every, k0, stop)))
            else:
                args.append(logs[plan.logged[a.node].key])
        status = int(module.run(k0, k1, n, dt, resume, failed, w_empty, *args))
        done = min(status if status >= 0 else k1, n)  # ticks whose updates were made
        for i, d in draws.items():
            d.consume(_hits(plan.nodes[i].every, k0, done))
        return status

    t0 = _time.perf_counter()
    hits_before = _cache_hits(module)
    call(0, 0, False)  # compiles, or loads numba's cache, for these argument types
    meta["compile_time_s"] = _time.perf_counter() - t0
    meta["compile_cached"] = _cache_hits(module) > hits_before
    open(base + ".ok", "a").close()  # compiled_support may skip the typing checks now

    view = _View(plan, outs)
    chunk = options.chunk_steps or 2000
    bar = _progress(n, options.progress)
    k, resume, filled = 0, False, 0
    try:
        while k <= n:
            k1 = min(k + chunk, n + 1)
            t_chunk = _time.perf_counter()
            status = call(k, k1, resume)
            end = k1 if status < 0 else status + 1  # ticks whose outputs are logged
            filled = (end - 1) // every + 1
            if status >= 0:
                _check(view, failed, status * dt, options, results, filled)
                k, resume = status, True
            else:
                if bar is not None:
                    bar.update(min(k1, n) - k)
                if not options.chunk_steps:  # aim at CHUNK_SECONDS of work per chunk
                    rate = (k1 - k) / max(_time.perf_counter() - t_chunk, 1e-6)
                    chunk = int(min(max(rate * CHUNK_SECONDS, 1000), 1e7))
                k, resume = k1, False
            _flush(sinks, results, filled)
    except KeyboardInterrupt:
        meta["interrupted"] = True
        meta["interrupted_at_s"] = float(min(k, n) * dt)
        _truncate(results, filled)
    finally:
        if bar is not None:
            bar.close()
    meta["failed_scenarios"] = np.flatnonzero(failed).tolist()
    meta["wall_time_s"] = _time.perf_counter() - started
    _flush(sinks, results, len(results.time))
    for sink in sinks:
        sink.close(results)
    return results


def _cache_hits(module) -> int:
    return sum(module.run.stats.cache_hits.values())
