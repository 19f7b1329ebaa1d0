"""Building a plan's compiled loop: per subsystem structure, cached, here or in the background.

* :class:`PlanBuild` (one per plan, made once: :func:`plan_build`) cuts the plan into
  subsystem instances (:mod:`~acsflow.runtime.partition`) and has
  :mod:`~acsflow.runtime.codegen` write one module per distinct *structure* and a small
  glue. A structure's module lives in the cache (``$ACSFLOW_CACHE`` or ``~/.cache/acsflow``)
  under a hash of its source, of the modules of its blocks and of the kernel functions they
  reach, of ``blocks.ops``, :mod:`~acsflow.runtime.jitops` and the numba version; each of
  its functions is a numba ``cfunc`` (``cache=True``), so three wheels, three detectors
  and every diagram using the same subsystem share one build, and a rewire compiles only
  the structures it touched plus the glue. The glue calls the functions by address (run-time
  data), so compiling it costs about a second whatever the pieces are. ``sub_<key>.ok`` /
  ``plan_<key>.ok`` mark finished builds; ``plan_<key>.lock`` is held while one process
  builds, so a second one waits for that build (saying for whom) instead of compiling it
  again. Parameter values, initial states, the batch size and which signals are logged are
  run-time data and never trigger a compile.
* :func:`compiled_entry`: the numba glue and its function addresses, loaded from the cache
  or compiled here, with a line per structure compiled.
* :func:`python_entry`: the same sources executed by Python (the blocks' kernels called as
  they are): no compile at all, same semantics, the same results bit for bit.
* :class:`Background`: builds the plan in another process (nice 5; blocks of one's own
  imported there by path) while the driver steps with the Python entry, then the driver
  switches at a chunk boundary (the state layout is the same).

Measured (session 8, 2-core EPYC at load 12-15, CPU seconds): a cold build of
patterns/F1.yaml (83 blocks, 11 instances of 5 structures) 30 s, against about 100 s for the
former whole-diagram fused loop (kernels inlined into one function: numba's typing of every
call site was 3/4 of it); acs.yaml 21 s against about 41 s. The price is run speed: the
functions cannot share registers or hoist parameter-only math (an ``exp`` of two parameters)
out of the tick loop, and each call costs a few ns: F1 1.6-1.8 us/step, acs.yaml 1.7x and
axis.yaml 4x the fused loop's ns/step on the same machine (docs/performance.md).
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import linecache
import os
import pickle
import subprocess
import sys
import threading
import time as _time

import numpy as np

from acsflow.runtime import codegen, partition
from acsflow.runtime.graph import Plan
from acsflow.runtime.jitops import register_ops

_KERNELS: dict[tuple[type, str], object] = {}  # (block class, kernel name) -> dispatcher
_MODULES: dict[str, object] = {}  # module name -> imported generated module
SHORTS = (("output", "out"), ("derivative", "der"), ("update", "upd"))
"""Kernel name -> the prefix of its global in the generated source."""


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


def c_array(a) -> np.ndarray:
    """A writable, C-contiguous float64 copy (so that argument types never change)."""
    return np.array(a, dtype=np.float64, order="C", copy=True)


def _row(a: np.ndarray):
    """Scenario 0's value of a (B, ...) array as the fused loop indexes it (``A[b]``)."""
    return float(a[0]) if a.ndim == 1 else np.ascontiguousarray(a[0])


def _sample_args(plan: Plan, nd, name: str):
    """Arguments like the ones the fused loop passes to a kernel (for typing checks)."""
    shapes = [m.output_shapes for m in plan.nodes]
    u = nd.block.InputTuple(*[0.0 if shapes[s][k] == () else np.zeros(shapes[s][k])
                              for s, k in nd.inputs])
    p = nd.block.ParamTuple(*[_row(c_array(nd.arrays[q.name])) for q in nd.block.params])
    args = [0.0, np.ascontiguousarray(nd.x0[0], dtype=np.float64), u, p]
    if name == "update":
        args.append(np.zeros(nd.noise))
    return args


def declared_problems(plan: Plan) -> list[str]:
    """What keeps ``plan`` off the compiled backend by declaration (no numba involved)."""
    problems = []
    integrator = plan.diagram.simulation.integrator
    if codegen.tableau_of(integrator) is None:
        problems.append(f"integrator {integrator!r}")
    return problems + [f"{nd.path} ({nd.block.__name__})" for nd in plan.nodes
                       if not nd.block.compiled]


def compiled_support(plan: Plan, probe=None, progress: bool = False) -> list[str]:
    """Blocks (``path (Type): reason``) that keep ``plan`` off the compiled backend.

    Declarations first (``compiled = False``, the integrator); then, unless a build is in
    the cache, the fused loop is compiled (not wasted: the run reuses it, ``probe`` being
    its arguments, see :func:`compiled_entry`). Only when that fails is each kernel typed
    alone for one scenario's arguments, to name the blocks numba cannot compile. Empty when
    the plan compiles.
    """
    problems = declared_problems(plan)
    if problems or cached(plan):
        return problems
    try:
        import numba
    except ImportError:
        return ["numba is not installed"]
    if probe is None:
        from acsflow.runtime.compiled import probe_args

        probe = probe_args(plan)
    try:
        compiled_entry(plan, probe, progress)
        return []
    except Exception as exc:  # noqa: BLE001 - any numba failure means "not compilable"
        fused = _first_line(exc)
    checked: dict[tuple, str | None] = {}
    for nd in plan.nodes:
        for name in partition.kernels_used(nd):
            sig = tuple(numba.typeof(a) for a in _sample_args(plan, nd, name))
            if (nd.block, name, sig) not in checked:
                checked[nd.block, name, sig] = _typing_problem(
                    numba.njit(error_model="numpy")(getattr(nd.block, name)), sig)
            if checked[nd.block, name, sig]:
                problems.append(f"{nd.path} ({nd.block.__name__}.{name}: "
                                f"{checked[nd.block, name, sig]})")
                break
    return problems or [f"the fused loop ({fused})"]


def _first_line(exc: BaseException) -> str:
    first = next((ln for ln in str(exc).splitlines() if ln.strip()), type(exc).__name__)
    return " ".join(first.split())[:160]


def _typing_problem(dispatcher, sig) -> str | None:
    try:
        dispatcher.compile(sig)
    except Exception as exc:  # noqa: BLE001 - any numba failure means "not compilable"
        return _first_line(exc)
    return None


def _structure_key(source: str, plan: Plan, nodes=None) -> str:
    """Hash of a generated source, the numba version and every module whose code ends up
    in its machine code (block modules, ops, the numba helpers, the modules of the kernel
    functions the kernels call), for the leaves ``nodes`` (default: all of the plan).

    Only what these leaves' kernels reach counts: a kernel function that none of them calls
    (e.g. of an FDI module that the CLI imports and an in-process run need not) leaves the
    key alone, so the same structure is one build whatever else the process imported."""
    import numba

    h = hashlib.sha256(source.encode())
    h.update(numba.__version__.encode())
    nodes = plan.nodes if nodes is None else nodes
    kernels, seen = [], set()
    for nd in nodes:
        for name in partition.kernels_used(nd):
            fn = getattr(nd.block, name)
            if fn not in seen:
                seen.add(fn)
                kernels.append((f"{nd.block.__qualname__}.{name}", fn))
    helpers = reached_kernel_functions([fn for _, fn in kernels])
    modules = {nd.block.__module__ for nd in nodes} | {"acsflow.blocks.ops",
                                                        "acsflow.runtime.jitops"}
    modules |= {fn.__module__ for fn in helpers if fn.__module__ in sys.modules}
    for module in sorted(modules):
        h.update(_remembered(sys.modules[module], inspect.getsource).encode())
    # The kernels themselves too: a block made at run time or a subclass that overrides a
    # kernel need not change its module's source.
    for label, fn in kernels:
        h.update(label.encode())
        h.update(_code_text(fn).encode())
    for fn in helpers:  # helpers the kernels call, wherever they live
        h.update(f"{fn.__module__}.{fn.__qualname__}".encode())
        h.update(_code_text(fn).encode())
    return h.hexdigest()[:20]


def reached_kernel_functions(functions) -> list:
    """The ``blocks.ops.kernel_function`` helpers that ``functions`` call, directly or
    through other helpers, sorted by module and name: a name the code uses (``co_names``,
    nested code objects included) that is, in the function's globals, a helper or a module
    or class holding one under a name the code also uses (``ops.where``, ``wheel.friction``)."""
    import acsflow.blocks.ops

    known = {id(fn): fn for fn in acsflow.blocks.ops.KERNEL_FUNCTIONS}
    found: dict[int, object] = {}
    todo = list(functions)
    while todo:
        fn = todo.pop()
        code = getattr(fn, "__code__", None)
        if code is None:
            continue
        names = _names(code)
        scope = getattr(fn, "__globals__", {})
        for name in names:
            obj = scope.get(name)
            candidates = [obj]
            if inspect.ismodule(obj) or inspect.isclass(obj):
                candidates += [getattr(obj, n, None) for n in names]
            for c in candidates:
                if id(c) in known and id(c) not in found:
                    found[id(c)] = c
                    todo.append(c)
    return sorted(found.values(), key=lambda f: (f.__module__, f.__qualname__))


def _names(code) -> set[str]:
    """Every name a code object and the code objects nested in it use."""
    names = set(code.co_names)
    for const in code.co_consts:
        if inspect.iscode(const):
            names |= _names(const)
    return names


_TEXTS: dict = {}  # module or code object -> its source text (of the code in memory)


def _remembered(obj, text) -> str:
    """``text(obj)``, worked out once per module or code object: the structure key is taken
    on every run, and reading the sources took ~35 ms of each axis.yaml run."""
    if obj not in _TEXTS:
        _TEXTS[obj] = text(obj)
    return _TEXTS[obj]


def _code_text(fn) -> str:
    """A function's source, or (made at run time) its bytecode, constants and names."""
    return _remembered(fn.__code__, lambda code: _read_code(fn))


def _read_code(fn) -> str:
    try:
        return inspect.getsource(fn)
    except (OSError, TypeError):
        code = fn.__code__
        return f"{code.co_code.hex()}|{code.co_consts!r}|{code.co_names!r}"


class PlanBuild:
    """Everything the compiled backend builds for one plan, worked out once per plan: the
    partition into subsystem instances, one generated module per distinct structure (its
    key, its path in the cache) and the glue that calls them (:mod:`~acsflow.runtime.codegen`).
    ``fn``: the addresses of the structures' functions in the glue's order, once built.
    """

    def __init__(self, plan: Plan):
        self.plan = plan
        self.layout = partition.layout(plan)
        self.structures: dict[str, dict] = {}  # key -> {source, path, table, label, functions}
        self.keys: list[str] = []  # per instance
        for r, inst in enumerate(self.layout.instances):
            text = codegen.instance_source(plan, inst)
            key = _structure_key(text, plan, [plan.nodes[g] for g in inst.nodes])
            self.keys.append(key)
            if key not in self.structures:
                self.structures[key] = {
                    "source": codegen.instance_source(plan, inst, key),
                    "path": os.path.join(cache_dir(), f"sub_{key}.py"),
                    "table": [(loc, plan.nodes[g].block,
                               partition.kernels_used(plan.nodes[g]))
                              for loc, g in enumerate(inst.nodes)],
                    "label": inst.label(plan),
                    "functions": [n for i, n in self.layout.functions if i == r]}
        text = codegen.glue_source(plan, self.layout, self.keys)
        self.key = _glue_key(text)
        self.glue = codegen.glue_source(plan, self.layout, self.keys, self.key)
        self.base = os.path.join(cache_dir(), f"plan_{self.key}")
        self.waited = 0.0  # seconds the last compiled_entry waited for another process
        self.fn: np.ndarray | None = None
        self.entry = None
        self.spent = (0.0, True)  # (seconds, cache hit) of the build, until a run reports it

    def cached(self) -> bool:
        """True when a finished build of this plan's glue is in the cache."""
        return os.path.exists(self.base + ".ok")

    def unbuilt_blocks(self) -> int:
        """Blocks in the distinct structures not yet in the cache (what a build compiles)."""
        sizes = {key: len(inst.nodes) for key, inst in zip(self.keys, self.layout.instances,
                                                            strict=True)}
        return sum(n for key, n in sizes.items()
                   if not os.path.exists(self.structures[key]["path"][:-3] + ".ok"))

    def structures_cached(self) -> int:
        return sum(os.path.exists(s["path"][:-3] + ".ok") for s in self.structures.values())

    def describe(self) -> str:
        """'F1 (83 blocks in 11 subsystems of 5 structures, 3 built; plan 504bd0d98503, ...)'."""
        n_inst, n_struct = len(self.layout.instances), len(self.structures)
        state = "cached build" if self.cached() else "no cached build"
        return (f"{self.plan.diagram.name} ({len(self.plan.nodes)} blocks in {n_inst} "
                f"subsystem{'s' * (n_inst != 1)} of {n_struct} structure"
                f"{'s' * (n_struct != 1)}, {self.structures_cached()} built; plan "
                f"{self.key[:12]}, {state})")

    def recipe(self, probe) -> dict:
        """What a new process needs to compile this build (picklable)."""
        self.write_sources()
        return {"structures": [(k, s["path"], s["table"], s["functions"], s["label"])
                               for k, s in self.structures.items()],
                "glue": (self.key, self.base + ".py"), "keys": self.keys,
                "functions": self.layout.functions, "probe": probe, "base": self.base}

    def write_sources(self) -> None:
        for s in self.structures.values():
            _write_once(s["path"], s["source"])
        _write_once(self.base + ".py", self.glue)

    def python_entry(self):
        """(the generated ``run`` executed by Python, calling the blocks' kernels as they
        are; ``FN``: indices into its table of functions).

        Scalars are numpy float64 throughout (``dt``, the parameters, every scalar signal), so
        that x/0 and overflows give inf/NaN as in numba and in the interpreter, not a Python
        exception.
        """
        modules = {}
        for key, s in self.structures.items():
            ns = _exec_python(s["source"], f"sub_{key}")
            _inject(ns, s["table"], getattr)
            modules[key] = ns
        table = [modules[self.keys[r]][name] for r, name in self.layout.functions]
        glue = _exec_python(self.glue, f"plan_{self.key}")
        glue["_call"] = lambda fn, *args: table[fn](*args)
        return glue["run"], np.arange(len(table), dtype=np.int64)


def plan_build(plan: Plan) -> PlanBuild:
    """The plan's :class:`PlanBuild` (made once per plan object)."""
    found = plan.__dict__.get("_build")
    if found is None:
        found = PlanBuild(plan)
        plan.__dict__["_build"] = found  # a frozen dataclass: the cache rides along
    return found


def _glue_key(source: str) -> str:
    import numba

    h = hashlib.sha256(source.encode())
    h.update(numba.__version__.encode())
    h.update(_remembered(sys.modules["acsflow.runtime.jitops"], inspect.getsource).encode())
    return h.hexdigest()[:20]


def paths(plan: Plan) -> tuple[str, str]:
    """(plan hash, path of the generated glue without '.py')."""
    b = plan_build(plan)
    return b.key, b.base


def cached(plan: Plan) -> bool:
    """True when a finished build of ``plan`` is in the cache."""
    return plan_build(plan).cached()


def describe(plan: Plan) -> str:
    return plan_build(plan).describe()


def _write_once(path: str, text: str) -> None:
    """Write a generated source to the cache if new. The first writer wins and the file is
    never replaced afterwards: numba's cache index records the source file's mtime, and a
    replaced file (same text, another mtime) would make every later process compile again."""
    if os.path.exists(path):
        return
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = f"{path}.{os.getpid()}.{threading.get_ident()}.tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
    try:
        os.link(tmp, path)
    except FileExistsError:
        pass
    except OSError:  # no hard links here: an atomic replace (same text) is second best
        os.replace(tmp, path)
    if os.path.exists(tmp):
        os.unlink(tmp)


_LOCAL = threading.RLock()  # one build at a time in this process (threads share a lock file)


class _BuildLock:
    """Held while this process compiles (or loads) a plan's build: ``flock`` on
    ``<key>.lock``, so two processes meeting the same plan (pytest-xdist workers, the CLI
    beside a study, ``--executor processes``) compile it once: the second waits, saying
    for whom, then loads the first one's build from numba's cache. Released by the kernel
    if the process dies. ``waited`` is the time spent waiting for another process."""

    def __init__(self, base: str, label: str = "", progress: bool = False):
        self.path, self.label, self.progress = base + ".lock", label, progress
        self.waited = 0.0

    def __enter__(self):
        _LOCAL.acquire()
        self.fh = None
        try:
            import fcntl

            self.fh = open(self.path, "a+")  # noqa: SIM115 - closed in __exit__
            try:
                fcntl.flock(self.fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                started = _time.perf_counter()
                if self.progress:
                    self.fh.seek(0)
                    holder = self.fh.read().strip() or "?"
                    print(f"acsflow: waiting for the build of {self.label} by pid {holder}",
                          file=sys.stderr)
                fcntl.flock(self.fh, fcntl.LOCK_EX)
                self.waited = _time.perf_counter() - started
            self.fh.seek(0)
            self.fh.truncate()
            self.fh.write(str(os.getpid()))
            self.fh.flush()
        except (ImportError, OSError):  # no flock (or a read-only cache): compile unlocked
            if self.fh is not None:
                self.fh.close()
                self.fh = None
        except BaseException:  # Ctrl-C while waiting for the other process's build
            if self.fh is not None:
                self.fh.close()
            _LOCAL.release()
            raise
        return self

    def __exit__(self, *exc):
        try:
            if self.fh is not None:
                self.fh.close()  # closing the file releases the flock
        finally:
            _LOCAL.release()
        return False


def _import(name: str, path: str):
    if name not in _MODULES:
        register_ops()
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module  # numba's cache finds the module's globals by name
        spec.loader.exec_module(module)
        _MODULES[name] = module
    return _MODULES[name]


def _inject(namespace: dict, table, make) -> None:
    """Give generated code its tuple classes and kernels (``make(block, name)``)."""
    for i, block, used in table:
        namespace[f"In_{i}"] = block.InputTuple
        namespace[f"Par_{i}"] = block.ParamTuple
        for name, short in SHORTS:
            if name in used:
                namespace[f"{short}_{i}"] = make(block, name)


CFUNC_SIGNATURE = None  # void(float64, int64, float64*, ..., int64* m, float64* d)


def _signature():
    global CFUNC_SIGNATURE
    if CFUNC_SIGNATURE is None:
        from numba import types

        f = types.CPointer(types.float64)
        CFUNC_SIGNATURE = types.void(types.float64, types.int64, f, f, f, f, f,
                                     types.CPointer(types.int64), f)
    return CFUNC_SIGNATURE


_CFUNCS: dict[tuple[str, str], object] = {}  # (structure key, function) -> numba cfunc


def _structure_functions(key: str, path: str, table, functions, label: str, progress: bool):
    """The cfuncs of one structure's functions: loaded from numba's cache or compiled here
    (one progress line per structure compiled)."""
    import numba

    todo = [n for n in functions if (key, n) not in _CFUNCS]
    if not todo:
        return [_CFUNCS[key, n] for n in functions]
    module = _import(f"acsflow_sub_{key}", path)
    _inject(vars(module), table, kernel)
    state = "cached" if os.path.exists(path[:-3] + ".ok") else "compiling"
    with _ticker(f"acsflow:   {label} (structure {key[:12]}, {len(todo)} functions, {state})",
                 progress and state == "compiling"):
        for name in todo:
            _CFUNCS[key, name] = numba.cfunc(_signature(), cache=True, nogil=True,
                                             error_model="numpy")(getattr(module, name))
    _touch(path[:-3] + ".ok")
    return [_CFUNCS[key, n] for n in functions]


def _assemble(recipe: dict, progress: bool = False):
    """Compile (or load) every structure's functions and import the glue: (glue module,
    the functions' addresses in the glue's order)."""
    found = {}
    for key, path, table, functions, label in recipe["structures"]:
        for name, cf in zip(functions, _structure_functions(key, path, table, functions, label,
                                                             progress), strict=True):
            found[key, name] = cf
    key, path = recipe["glue"]
    glue = _import(f"acsflow_plan_{key}", path)
    fn = np.array([found[recipe["keys"][r], name].address for r, name in recipe["functions"]],
                  dtype=np.int64)
    return glue, fn


def compiled_entry(plan: Plan, probe, progress: bool = False):
    """(numba ``run``, seconds spent compiling, loading or waiting, served by numba's cache),
    for the argument types of ``probe`` (a call that does no work). The function addresses
    the run passes as ``FN`` are ``plan_build(plan).fn``. With ``progress`` a line on stderr
    says what is compiled, and one per structure compiled."""
    started = _time.perf_counter()
    b = plan_build(plan)
    if b.entry is not None:  # built in this process already (by compiled_support, say): the
        # first run after it reports what that build cost, the later ones nothing
        spent, b.spent = b.spent, (0.0, True)
        return (b.entry, *spent)
    hits = _all_hits()
    b.write_sources()  # also makes the cache folder, where the lock file lives
    with _BuildLock(b.base, b.describe(), progress) as lock:
        verb = "loading" if b.cached() else "compiling"
        if progress and verb == "compiling":
            print(f"acsflow: {verb} {b.describe()}", file=sys.stderr)
        glue, fn = _assemble(b.recipe(None), progress)
        with _ticker("acsflow:   the glue", progress and verb == "compiling"):
            glue.run(*probe)
        _mark_built(b.recipe(None))
    b.waited, b.fn, b.entry = lock.waited, fn, glue.run
    b.spent = (_time.perf_counter() - started, _all_hits() > hits)
    return (glue.run, *b.spent)


def _all_hits() -> int:
    cfuncs = sum(getattr(cf, "cache_hits", 0) for cf in _CFUNCS.values())
    return cfuncs + sum(_cache_hits(m.run) for m in _MODULES.values() if hasattr(m, "run"))


def _mark_built(recipe: dict) -> None:
    for entry in recipe["structures"]:
        _touch(entry[1][:-3] + ".ok")
    _touch(recipe["base"] + ".ok")


class _Python:
    """Stands in for numba where the generated source runs as Python."""

    @staticmethod
    def njit(*args, **kwargs):
        return lambda fn: fn


def _exec_python(source: str, name: str) -> dict:
    source = source.replace("import numba\n", "", 1)
    namespace = {"__name__": f"acsflow_{name}_python", "numba": _Python}
    filename = f"<acsflow {name}>"
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    exec(compile(source, filename, "exec"), namespace)  # noqa: S102 - our generated code
    return namespace


def python_entry(plan: Plan):
    """(the generated ``run`` executed by Python, its ``FN``): :meth:`PlanBuild.python_entry`."""
    return plan_build(plan).python_entry()


def _own_modules(recipe: dict) -> list[str]:
    """Files of the block modules of one's own that a build needs (imported by path in a
    new process before the recipe is unpickled: runtime/blockmodules.py names them)."""
    files = []
    for entry in recipe["structures"]:
        for _, block, _ in entry[2]:
            module = sys.modules.get(block.__module__)
            path = getattr(module, "__file__", None)
            if block.__module__.startswith("acsflow_blocks_") and path and path not in files:
                files.append(path)
    return files


class Background:
    """The plan's build compiled into the cache by another process (``nice 5``).

    Blocks of one's own (``imports:``, ``--blocks``) are imported there by path first.
    Raises ``pickle.PicklingError`` (or TypeError/AttributeError) when a block class cannot
    be named by a new process (made at run time); the caller then compiles here.
    """

    def __init__(self, plan: Plan, probe):
        b = plan_build(plan)
        self.base = b.base
        self.started = _time.perf_counter()
        self.proc, self.pid = None, _builder(self.base)
        if self.pid is not None:  # another run is compiling this structure: wait for it
            return
        recipe = b.recipe(probe)
        payload = (pickle.dumps({"sys_path": sys.path, "own": _own_modules(recipe)})
                   + pickle.dumps(recipe))
        with open(self.base + ".log", "wb") as log:
            # a session of its own: Ctrl-C stops the run, not the build (the next run uses it)
            self.proc = subprocess.Popen(
                [sys.executable, "-c", "from acsflow.runtime.build import _child; _child()"],
                stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=log,
                start_new_session=True)
        self.pid = self.proc.pid
        with open(self.base + ".building", "w") as fh:  # the child removes it when done
            fh.write(str(self.pid))
        self.proc.stdin.write(payload)
        self.proc.stdin.close()

    def poll(self) -> str | None:
        """None while compiling; then "" (built) or the last line of the failure."""
        if os.path.exists(self.base + ".ok"):
            return ""
        if self.proc is None:  # another run's build
            return None if _alive(self.pid) else "the other run's build stopped"
        code = self.proc.poll()
        if code is None:
            return None
        if code == 0:
            return ""
        with open(self.base + ".log", encoding="utf-8", errors="replace") as fh:
            lines = [ln.strip() for ln in fh if ln.strip()]
        return (lines[-1] if lines else f"exit code {code}")[:160]

    @property
    def elapsed(self) -> float:
        return _time.perf_counter() - self.started


def _child() -> None:
    """The background build: import the blocks of one's own, compile the build for the
    probe's types, mark it done."""
    os.nice(5)
    stream = sys.stdin.buffer
    context = pickle.load(stream)
    sys.path[:] = context["sys_path"]
    from acsflow.runtime.blockmodules import import_module

    for path in context["own"]:
        import_module(path)
    recipe = pickle.load(stream)
    try:
        with _BuildLock(recipe["base"]):
            glue, _ = _assemble(recipe)
            glue.run(*recipe["probe"])
            _mark_built(recipe)
    finally:
        if os.path.exists(recipe["base"] + ".building"):
            os.unlink(recipe["base"] + ".building")


def _builder(base: str) -> int | None:
    """The pid of a live background build of this plan, else None."""
    try:
        with open(base + ".building") as fh:
            pid = int(fh.read().strip() or 0)
    except (OSError, ValueError):
        return None
    return pid if _alive(pid) else None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except (OSError, ProcessLookupError):
        return False
    return True


def _touch(path: str) -> None:
    open(path, "a").close()


def _ticker(text: str, enabled: bool):
    """A context that shows ``text`` and the elapsed seconds on stderr, once a second."""
    return _Ticker(text) if enabled else _Quiet()


class _Quiet:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


class _Ticker:
    def __init__(self, text: str):
        self.text, self.stop = text, threading.Event()

    def _show(self, end: str = "") -> None:
        sys.stderr.write(f"\r{self.text}: {_time.perf_counter() - self.started:.0f} s{end}")
        sys.stderr.flush()

    def _run(self) -> None:
        while not self.stop.wait(1.0):
            self._show()

    def __enter__(self):
        self.started = _time.perf_counter()
        self._show()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join()
        self._show(" - failed\n" if exc[0] else " - done\n")
        return False


def _cache_hits(dispatcher) -> int:
    return sum(dispatcher.stats.cache_hits.values())
