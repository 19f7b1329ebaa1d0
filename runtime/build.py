"""Building a plan's fused loop: cached, compiled here, or in the background meanwhile.

* :mod:`acsflow.runtime.codegen` writes the source of ``run(b0, b1, k0, k1, ...)``, the
  plan's whole time loop for scenarios ``[b0, b1)``. It depends only on the structure, so it
  is written to the cache directory (``$ACSFLOW_CACHE`` or ``~/.cache/acsflow``) under a
  hash of that source, of the block modules' source, of ``blocks.ops``, of
  :mod:`~acsflow.runtime.jitops` and of the numba version, and imported from there, so
  numba's ``cache=True`` keeps the machine code across processes (``<key>.ok`` marks a
  finished build; ``<key>.lock`` is held while one process compiles, so a second one waits
  for that build instead of compiling it again). Only the kernel functions the plan's
  kernels reach enter the key, so what else a process imported (the CLI imports the FDI
  modules) does not change it. Parameter values, initial states and the batch size are
  run-time arguments and never trigger a recompile.
* :func:`compiled_entry`: the numba ``run``, loaded from the cache or compiled here, with
  a progress line that says what is compiled and for how long.
* :func:`python_entry`: the same source executed by Python (``njit`` replaced by the
  identity, the blocks' kernels called as they are): no compile at all, same semantics,
  the same results bit for bit (same kernels, same floating-point operations in the same
  order); about 30-60x slower than the fused loop, 2x faster than the interpreter at B = 1.
* :class:`Background`: compiles the fused loop into the cache in another process (nice 5;
  blocks of one's own imported there by path first) while the driver steps with the
  Python entry, then the driver switches at a chunk boundary (the state layout is the same).

Measured on the single-axis diagram (19 blocks, 2-core EPYC, empty cache): numba's typing
and lowering of the inlined kernels take about 3/4 of a cold compile, LLVM the rest; the
former parallel (``prange``) build compiled the loop twice and cost 60 s of CPU, this one
about 15 s. Kernels are inlined (``inline='always'``): out-of-line, cached kernels compiled
4 s faster but ran the loop 30 % slower.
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

from acsflow.runtime import codegen, jitops
from acsflow.runtime.cachedir import cache_root
from acsflow.runtime.calls import scenario_shaped
from acsflow.runtime.graph import Plan
from acsflow.runtime.integrators import INTEGRATORS
from acsflow.runtime.jitops import register_ops
from acsflow.runtime.shapes import noise_shape, state_shape

_KERNELS: dict[tuple[type, str], object] = {}  # (block class, kernel name) -> dispatcher
_MODULES: dict[str, object] = {}  # module name -> imported generated module
SHORTS = (("output", "out"), ("derivative", "der"), ("update", "upd"))
"""Kernel name -> the prefix of its global in the generated source."""


def cache_dir() -> str:
    """Where generated sources (and numba's cache beside them) live."""
    return os.path.join(cache_root(), "compiled")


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
    def shaped(flat, shape):  # a state or draws as the loop passes them (runtime/shapes)
        v = scenario_shaped(np.asarray(flat, dtype=np.float64)[:, None], 0, shape)
        return v if np.ndim(v) == 0 else np.ascontiguousarray(v)

    args = [0.0, shaped(nd.x0[0], state_shape(nd.block, nd.values)), u, p]
    if name == "update":
        args.append(shaped(np.zeros(nd.noise), noise_shape(nd.block, nd.values)))
    return args


def declared_problems(plan: Plan) -> list[str]:
    """What keeps ``plan`` off the compiled backend by declaration (no numba involved)."""
    problems = []
    integrator = plan.diagram.simulation.integrator
    if codegen.tableau_of(integrator) is None:
        problems.append(unchained(integrator))
    return problems + [f"{nd.path} ({nd.block.__name__})" for nd in plan.nodes
                       if not nd.block.compiled]


def unchained(integrator: str) -> str:
    """Why the code generator cannot write ``integrator``, naming it: a stage of its tableau
    reads more than the stage before (runtime/integrators/tableau.py ``chained``)."""
    tab = INTEGRATORS.get(integrator)
    if tab is None:
        return f"integrator {integrator!r} (no such tableau)"
    i, row = next((i, row) for i, row in enumerate(tab.a) if any(v != 0.0 for v in row[:-1]))
    reads = ", ".join(str(j + 1) for j, v in enumerate(row) if v != 0.0)
    return (f"integrator {integrator!r} (its stage {i + 1} reads stages {reads}; the code "
            "generator chains each stage on the one before only)")


def compiled_support(plan: Plan, probe, progress: bool = False) -> list[str]:
    """Blocks (``path (Type): reason``) that keep ``plan`` off the compiled backend.

    Declarations first (``compiled = False``, the integrator); then, unless a build is in
    the cache, the fused loop is compiled (not wasted: the run reuses it, ``probe()`` being
    its arguments, see :func:`compiled_entry`; runtime/compiled.py hands them in). Only
    when that fails is each kernel typed alone for one scenario's arguments, to name the
    blocks numba cannot compile. Empty when the plan compiles.
    """
    problems = declared_problems(plan)
    if problems or cached(plan):
        return problems
    try:
        import numba
    except ImportError:
        return ["numba is not installed"]
    try:
        compiled_entry(plan, probe(), progress, keep=True)
        return []
    except Exception as exc:  # noqa: BLE001 - any numba failure means "not compilable"
        fused = _first_line(exc)
    checked: dict[tuple, str | None] = {}
    for nd in plan.nodes:
        for name in codegen.kernels_used(nd):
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


def numba_version() -> str:
    """numba's version without importing numba (0.2-0.5 s: a run in Python needs none)."""
    if "numba" in sys.modules:
        return sys.modules["numba"].__version__
    from importlib.metadata import version

    return version("numba")


def _structure_key(source: str, plan: Plan, nodes=None, ops: str = "acsflow.runtime.jitops"
                   ) -> str:
    """Hash of the generated source, the numba version and every module whose code ends up
    in the machine code (block modules, ops, the numba helpers' module ``ops``, the modules
    of the kernel functions the kernels call), for the leaves ``nodes`` (default: the plan's).

    Only what this plan's kernels reach counts: a kernel function that no kernel of the plan
    calls (e.g. of an FDI module that the CLI imports and an in-process run need not) leaves
    the key alone, so the same diagram is one build whatever else the process imported."""
    h = hashlib.sha256(source.encode())
    h.update(numba_version().encode())
    nodes = plan.nodes if nodes is None else nodes
    kernels, seen = [], set()
    for nd in nodes:
        for name in codegen.kernels_used(nd):
            fn = getattr(nd.block, name)
            if fn not in seen:
                seen.add(fn)
                kernels.append((f"{nd.block.__qualname__}.{name}", fn))
    helpers = reached_kernel_functions([fn for _, fn in kernels])
    modules = {nd.block.__module__ for nd in nodes} | {"acsflow.blocks.ops",
                                                        "acsflow.runtime.jitops", ops}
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


def paths(plan: Plan) -> tuple[str, str]:
    """(structure hash, path of the generated module without '.py')."""
    key = _structure_key(codegen.generate(plan), plan)
    return key, os.path.join(cache_dir(), f"plan_{key}")


def cached(plan: Plan) -> bool:
    """True when a finished build of ``plan``'s structure is in the cache."""
    return os.path.exists(paths(plan)[1] + ".ok")


def _write_source(plan: Plan) -> tuple[str, str]:
    """(key, path of the generated .py), written to the cache if new."""
    key, base = paths(plan)
    path = base + ".py"
    if not os.path.exists(path):
        write_once(path, codegen.generate(plan, key))
    return key, path


def write_once(path: str, text: str) -> None:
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
    """Held while this process compiles (or loads) a structure: ``flock`` on ``<key>.lock``,
    so two processes meeting the same structure (pytest-xdist workers, the CLI beside a
    study, ``--executor processes``) compile it once: the second waits, then loads the
    first one's build from numba's cache. Released by the kernel if the process dies."""

    def __init__(self, base: str, label: str = "", progress: bool = False):
        self.path, self.label, self.progress = base + ".lock", label, progress
        self.waited = 0.0  # seconds spent waiting for another process's build

    def __enter__(self):
        _LOCAL.acquire()
        self.fh = None
        try:
            import fcntl

            self.fh = open(self.path, "a+")  # noqa: SIM115 - closed in __exit__
            try:
                fcntl.flock(self.fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:  # another process builds it: say so, then wait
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
            self.fh.write(str(os.getpid()))  # whom the next waiter waits for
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


def _import(key: str, path: str, name: str = ""):
    """The generated module at ``path``, imported once as ``name`` (default
    ``acsflow_plan_<key>``)."""
    name = name or f"acsflow_plan_{key}"
    if name not in _MODULES:
        register_ops()
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module  # numba's cache finds the module's globals by name
        spec.loader.exec_module(module)
        _MODULES[name] = module
    return _MODULES[name]


def _kernel_table(plan: Plan) -> list[tuple[int, type, list[str]]]:
    return [(nd.index, nd.block, codegen.kernels_used(nd)) for nd in plan.nodes]


def _inject(namespace: dict, table, make) -> None:
    """Give the generated code its tuple classes and kernels (``make(block, name)``)."""
    for i, block, used in table:
        namespace[f"In_{i}"] = block.InputTuple
        namespace[f"Par_{i}"] = block.ParamTuple
        for name, short in SHORTS:
            if name in used:
                namespace[f"{short}_{i}"] = make(block, name)


def load(plan: Plan):
    """The generated numba module for ``plan``, kernels injected (nothing compiled yet)."""
    key, path = _write_source(plan)
    module = _import(key, path)
    _inject(vars(module), _kernel_table(plan), kernel)
    return module


def compiled_entry(plan: Plan, probe, progress: bool = False, keep: bool = False):
    """(numba ``run``, compile or cache-load seconds, served by numba's cache), for the
    argument types of ``probe`` (a call that does no work). With ``progress`` a line on
    stderr says what is compiled, whether a cached build exists, and the elapsed time.
    ``keep``: the build is made before its run (by compiled_support), and that run's call
    reports its cost (once)."""
    started = _time.perf_counter()
    entry = load(plan).run
    if entry.overloads:  # compiled in this process already (by compiled_support, say): the
        # first run after it reports what that build cost, the later ones nothing
        return (entry, *SPENT.pop(paths(plan)[1], (0.0, True)))
    hits = _cache_hits(entry)
    base = paths(plan)[1]
    # another process compiling it: wait (saying for whom), then load its build
    with _BuildLock(base, describe(plan), progress) as lock:
        WAITED[base] = lock.waited
        if entry.overloads:  # another thread of this process compiled it meanwhile
            return entry, _time.perf_counter() - started, True
        verb = "loading" if cached(plan) else "compiling"
        with _ticker(f"acsflow: {verb} {describe(plan)}", progress):
            entry(*probe)
        _touch(base + ".ok")
    spent = (_time.perf_counter() - started, _cache_hits(entry) > hits)
    if keep:  # compiled before its run (compiled_support): the run reports it
        SPENT[base] = spent
    return (entry, *spent)


SPENT: dict[str, tuple[float, bool]] = {}
"""(seconds, cache hit) of the build made in this process, per structure (its base path),
until a run reports it."""


WAITED: dict[str, float] = {}
"""Seconds the last compiled_entry of a structure (its base path) waited for another process."""


def describe(plan: Plan) -> str:
    """'axis (19 blocks, structure 504bd0d98503, no cached build)'."""
    state = "cached build" if cached(plan) else "no cached build"
    return (f"{plan.diagram.name} ({len(plan.nodes)} blocks, structure "
            f"{paths(plan)[0][:12]}, {state})")


class _Python:
    """Stands in for numba where the generated source runs as Python."""

    @staticmethod
    def njit(*args, **kwargs):
        return lambda fn: fn


def python_entry(plan: Plan):
    """The generated ``run`` executed by Python, calling the blocks' kernels as they are.

    Scalars are numpy float64 throughout (``dt``, the parameters, every scalar signal), so
    that x/0 and overflows give inf/NaN as in numba and in the interpreter, not a Python
    exception.
    """
    key = paths(plan)[0]
    namespace = exec_python(codegen.generate(plan, key), f"plan_{key}")
    _inject(namespace, _kernel_table(plan), getattr)
    namespace.update(_scalar=_scalar_py, _fill=_fill_py)
    return namespace["run"]


def _scalar_py(v):
    """``jitops._scalar`` for the Python tier, at once where the kernel returned a float64
    (most scalar ports): the helpers were 2/5 of its time on axis.yaml."""
    return v if type(v) is np.float64 else jitops._scalar(v)


def _fill_py(dst, v):
    """``jitops._fill`` for the Python tier, one assignment where ``v`` is a number, an
    array of ``dst``'s shape or a tuple as long as a 1-D ``dst`` (the same values)."""
    t = type(v)
    if t is np.float64 or (t is np.ndarray and v.shape == dst.shape):
        dst[...] = v
        return
    if t is tuple and dst.ndim == 1 and len(v) == dst.shape[0]:
        try:
            dst[:] = v  # numbers; a tuple holding arrays raises and takes the general way
            return
        except (ValueError, TypeError):
            pass
    jitops._fill(dst, v)


def exec_python(source: str, name: str) -> dict:
    """The namespace of a generated source executed by Python (numba's decorator a no-op)."""
    source = source.replace("import numba\n", "", 1)
    namespace = {"__name__": f"acsflow_{name}_python", "numba": _Python}
    filename = f"<acsflow {name}>"
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    exec(compile(source, filename, "exec"), namespace)  # noqa: S102 - our generated code
    return namespace


class Background:
    """The fused loop compiled into the cache by another process (``nice 5``).

    Raises ``pickle.PicklingError`` (or TypeError/AttributeError) when a block class cannot
    be named by a new process (made at run time); the caller then compiles here.
    """

    def __init__(self, plan: Plan, probe):
        key, path = _write_source(plan)
        self.base = paths(plan)[1]
        self.started = _time.perf_counter()
        self.proc, self.pid = None, _builder(self.base)
        if self.pid is not None:  # another run is compiling this structure: wait for it
            return
        table = _kernel_table(plan)
        payload = (pickle.dumps({"sys_path": sys.path, "own": _own_modules(table)})
                   + pickle.dumps({"key": key, "path": path, "table": table,
                                   "probe": probe, "base": self.base}))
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


def _own_modules(table) -> list[str]:
    """Files of the block modules of one's own that the plan uses (``imports:``,
    ``--blocks``: runtime/blockmodules.py names them by path), for a new process to import
    by path before it unpickles their classes."""
    files = []
    for _, block, _ in table:
        path = getattr(sys.modules.get(block.__module__), "__file__", None)
        if block.__module__.startswith("acsflow_blocks_") and path and path not in files:
            files.append(path)
    return files


def _child() -> None:
    """The background build: import the blocks of one's own, compile the fused loop for
    the probe's types, mark it done."""
    os.nice(5)
    context = pickle.load(sys.stdin.buffer)
    sys.path[:] = context["sys_path"]
    from acsflow.runtime.blockmodules import import_module

    for path in context["own"]:
        import_module(path)
    job = pickle.load(sys.stdin.buffer)
    try:
        module = _import(job["key"], job["path"])
        _inject(vars(module), job["table"], kernel)
        with _BuildLock(job["base"]):
            module.run(*job["probe"])
            _touch(job["base"] + ".ok")
    finally:
        if os.path.exists(job["base"] + ".building"):
            os.unlink(job["base"] + ".building")


def _builder(base: str) -> int | None:
    """The pid of a live background build of this structure, else None."""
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
