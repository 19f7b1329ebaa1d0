"""Building a plan as composed code: one module per subsystem structure, a small glue.

* :class:`PlanBuild` (one per plan, made once: :func:`plan_build`) cuts the plan into
  subsystem instances (:mod:`~acsflow.runtime.partition`) and has
  :mod:`~acsflow.runtime.compose` write one module per distinct *structure* and the glue.
  A structure's module lives in the cache (``$ACSFLOW_CACHE`` or ``~/.cache/acsflow``,
  beside the fused loops of :mod:`~acsflow.runtime.build`) under a hash of its source, of
  the modules of its blocks and of the kernel functions they reach, of ``blocks.ops``,
  :mod:`~acsflow.runtime.jitops`, :mod:`~acsflow.runtime.compose_ops` and the numba version;
  each of its functions is a numba ``cfunc`` (``cache=True``), so three wheels, three
  detectors and every diagram using the same subsystem share one build, and a rewire
  compiles only the structures it touched plus the glue. A coupled set
  (partition.CoupledSet, compose.set_source) is one more structure, keyed the same way
  over its members' blocks: a rewire of one member compiles the set again. The glue calls
  the functions by address (run-time data). ``sub_<key>.ok`` / ``glue_<key>.ok`` mark
  finished builds; ``glue_<key>.lock`` is held while one process builds (build.py's
  lock), so a second one waits for it. Parameter values, initial states, the batch size
  and which signals are logged are run-time data and never trigger a compile.
* :meth:`PlanBuild.compiled_entry`: the numba glue and its function addresses, loaded from
  the cache or compiled here. The structure functions not yet built compile in
  :func:`build_jobs` processes (``$ACSFLOW_BUILD_JOBS``, default the usable cores: numba
  compiles on one core): helper processes (:class:`_Helpers`) and this one, which compiles
  the glue first (it calls the functions by address, so it needs none of them), every
  process taking the costliest function no other has claimed; then this process loads the
  helpers' functions from numba's cache. The fused loop's background build (build.py)
  starts only after, when the run steps.

Measured (docs/performance.md, sessions 8 to 11): a cold build of patterns/F1.yaml
(11 instances of 5 structures and its coupled set since session 11) about 20-26 s of CPU,
in two processes of about 10-13 s each
(session 9: 27 s in one; the glue alone 6.1 s before its stack buffers were zeroed by
memset, runtime/jitops.py) against about 100 s for the fused loop;
the price is run speed (axis.yaml about 3x the fused loop's ns/step), so ``auto`` uses it only
where no fused build is cached and a compile is needed anyway (runtime/backends.py).
"""

from __future__ import annotations

import hashlib
import inspect
import os
import pickle
import shutil
import subprocess
import sys
import time as _time

import numpy as np

from acsflow.runtime import compose, partition
from acsflow.runtime.build import (
    _BuildLock,
    _cache_hits,
    _import,
    _inject,
    _own_modules,
    _remembered,
    _structure_key,
    _ticker,
    _touch,
    cache_dir,
    kernel,
    write_once,
)
from acsflow.runtime.codegen import kernels_used
from acsflow.runtime.compose_ops import register_compose_ops
from acsflow.runtime.graph import Plan

OPS = "acsflow.runtime.compose_ops"


class PlanBuild:
    """Everything the composed backend builds for one plan, worked out once per plan: the
    partition into subsystem instances, one generated module per distinct structure (its
    key, its path in the cache) and the glue that calls them. ``fn``: the addresses of the
    structures' functions in the glue's order, once built."""

    def __init__(self, plan: Plan):
        self.plan = plan
        self.layout = partition.layout(plan)
        self.structures: dict[str, dict] = {}  # key -> {source, path, table, label, functions}
        self.keys: list[str] = []  # per instance
        for r, inst in enumerate(self.layout.instances):
            text = compose.instance_source(plan, inst)
            key = _structure_key(text, plan, [plan.nodes[g] for g in inst.nodes], OPS)
            self.keys.append(key)
            if key not in self.structures:
                self.structures[key] = {
                    "source": compose.instance_source(plan, inst, key),
                    "path": os.path.join(cache_dir(), f"sub_{key}.py"),
                    "table": [(loc, plan.nodes[g].block, kernels_used(plan.nodes[g]))
                              for loc, g in enumerate(inst.nodes)],
                    "label": inst.label(plan),
                    "functions": [n for i, n in self.layout.functions if i == r]}
        self.set_keys: list[str] = []  # per coupled set (partition.CoupledSet)
        for cset in self.layout.sets:
            members = [self.layout.instances[r] for r in cset.members]
            text = compose.set_source(plan, self.layout, cset)
            key = _structure_key(text, plan, [plan.nodes[g] for inst in members
                                              for g in inst.nodes], OPS)
            self.set_keys.append(key)
            if key not in self.structures:
                self.structures[key] = {
                    "source": compose.set_source(plan, self.layout, cset, key),
                    "path": os.path.join(cache_dir(), f"sub_{key}.py"),
                    "table": [(f"{member}_{loc}", plan.nodes[g].block,
                               kernels_used(plan.nodes[g]))
                              for member, inst in enumerate(members)
                              for loc, g in enumerate(inst.nodes)],
                    "label": "coupled set of " + ", ".join(i.label(plan) for i in members),
                    "functions": [n for u, n in self.layout.functions if u == cset.unit]}
        text = compose.glue_source(plan, self.layout, self.keys, set_keys=self.set_keys)
        self.key = _glue_key(text)
        self.glue = compose.glue_source(plan, self.layout, self.keys, self.key, self.set_keys)
        self.base = os.path.join(cache_dir(), f"glue_{self.key}")
        self.waited = 0.0  # seconds the last compiled_entry waited for another process
        self.fn: np.ndarray | None = None
        self.entry = None
        self.spent = (0.0, True)  # (seconds, cache hit) of the build, until a run reports it

    def fn_order(self) -> list[tuple[str, str]]:
        """(structure key, function) of every entry of the glue's ``FN``, in order: the
        functions of the instances, then those of the coupled sets."""
        units = self.keys + self.set_keys
        return [(units[r], name) for r, name in self.layout.functions]

    def cached(self) -> bool:
        """True when a finished build of this plan's glue is in the cache."""
        return os.path.exists(self.base + ".ok")

    def unbuilt_seconds(self) -> float:
        """Estimated CPU seconds to compile the functions of the structures not yet in the
        cache (:func:`_cost`): what a build of this plan compiles."""
        return sum(_cost(s["source"]).get(name, 1.0) for s in self.structures.values()
                   if not os.path.exists(s["path"][:-3] + ".ok") for name in s["functions"])

    def describe(self) -> str:
        """'F1 (86 blocks in 11 subsystems of 5 structures and 1 coupled set, 3 of 6
        built; glue 504bd0d98503)'."""
        n_inst, n_struct = len(self.layout.instances), len(set(self.keys))
        n_sets = len(set(self.set_keys))
        built = sum(os.path.exists(s["path"][:-3] + ".ok") for s in self.structures.values())
        sets = f" and {n_sets} coupled set{'s' * (n_sets != 1)}" if n_sets else ""
        return (f"{self.plan.diagram.name} ({len(self.plan.nodes)} blocks in {n_inst} "
                f"subsystem{'s' * (n_inst != 1)} of {n_struct} structure"
                f"{'s' * (n_struct != 1)}{sets}, {built} of {len(self.structures)} built; "
                f"glue {self.key[:12]})")

    def write_sources(self) -> None:
        for s in self.structures.values():
            write_once(s["path"], s["source"])
        write_once(self.base + ".py", self.glue)

    def compiled_entry(self, probe, progress: bool = False):
        """(numba ``run``, seconds spent compiling, loading or waiting, served by numba's
        cache), for the argument types of ``probe``; ``self.fn`` then holds the addresses
        the run passes as ``FN``. With ``progress`` lines on stderr: the glue, then the
        functions (one line for them all in several processes, else one per structure)."""
        if self.entry is not None:  # built in this process already: the first run after
            spent, self.spent = self.spent, (0.0, True)  # it reports what the build cost
            return (self.entry, *spent)
        started = _time.perf_counter()
        hits = _all_hits()
        self.write_sources()  # also makes the cache folder, where the lock file lives
        with _BuildLock(self.base, self.describe(), progress) as lock:
            compiling = not self.cached()
            if progress and compiling:
                print(f"acsflow: composing {self.describe()}", file=sys.stderr)
            helpers = _Helpers(self)
            try:
                register_compose_ops()
                glue = _import(self.key, self.base + ".py", f"acsflow_glue_{self.key}")
                with _ticker("acsflow:   the glue", progress and compiling):
                    glue.run(*probe)  # it calls the functions by address: needs none of them
                helpers.take_part(progress)
            finally:
                helpers.wait(kill=sys.exc_info()[0] is not None)
            found = {}  # what the helpers compiled is loaded from numba's cache here
            for key, s in self.structures.items():
                for name, cf in zip(s["functions"], _structure_functions(key, s, False),
                                    strict=True):
                    found[key, name] = cf
            _touch(self.base + ".ok")
        self.fn = np.array([found[f].address for f in self.fn_order()], dtype=np.int64)
        self.waited, self.entry = lock.waited, glue.run
        served = _all_hits() > hits and not helpers.compiled
        self.spent = (_time.perf_counter() - started, served)
        return (self.entry, *self.spent)


def plan_build(plan: Plan) -> PlanBuild:
    """The plan's :class:`PlanBuild` (made once per plan object)."""
    found = plan.__dict__.get("_compose")
    if found is None:
        found = PlanBuild(plan)
        plan.__dict__["_compose"] = found  # a frozen dataclass: the cache rides along
    return found


def _glue_key(source: str) -> str:
    import numba

    h = hashlib.sha256(source.encode())
    h.update(numba.__version__.encode())
    for module in ("acsflow.runtime.jitops", OPS):
        h.update(_remembered(sys.modules[module], inspect.getsource).encode())
    return h.hexdigest()[:20]


_SIGNATURE = []  # void(float64, int64, float64*, ..., int64* m, float64* d), made once


def _signature():
    if not _SIGNATURE:
        from numba import types

        f = types.CPointer(types.float64)
        _SIGNATURE.append(types.void(types.float64, types.int64, f, f, f, f, f,
                                     types.CPointer(types.int64), f))
    return _SIGNATURE[0]


_CFUNCS: dict[tuple[str, str], object] = {}  # (structure key, function) -> numba cfunc


def _structure_functions(key: str, s: dict, progress: bool, names=None):
    """The cfuncs of one structure's functions (``names``, default all): loaded from
    numba's cache or compiled here (one progress line per structure compiled); the
    structure is marked built once all its functions are."""
    import numba

    names = s["functions"] if names is None else names
    todo = [n for n in names if (key, n) not in _CFUNCS]
    if todo:
        register_compose_ops()
        path = s["path"]
        module = _import(key, path, f"acsflow_sub_{key}")
        _inject(vars(module), s["table"], kernel)
        state = "cached" if os.path.exists(path[:-3] + ".ok") else "compiling"
        with _ticker(f"acsflow:   {s['label']} (structure {key[:12]}, {len(todo)} functions, "
                     f"{state})", progress and state == "compiling"):
            for name in todo:
                _CFUNCS[key, name] = numba.cfunc(_signature(), cache=True, nogil=True,
                                                 error_model="numpy")(getattr(module, name))
        if all((key, n) in _CFUNCS for n in s["functions"]):
            _touch(path[:-3] + ".ok")
    return [_CFUNCS[key, n] for n in names]


def _all_hits() -> int:
    from acsflow.runtime.build import _MODULES

    cfuncs = sum(getattr(cf, "cache_hits", 0) for cf in _CFUNCS.values())
    return cfuncs + sum(_cache_hits(m.run) for name, m in _MODULES.items()
                        if name.startswith("acsflow_glue_"))


def build_jobs() -> int:
    """Processes a composed build compiles in: ``$ACSFLOW_BUILD_JOBS``, else the cores this
    process may use. numba compiles on one core, so the functions of distinct structures
    (and of one) compile side by side, each helper process writing numba's cache entries,
    which this process then loads."""
    try:
        return max(1, int(os.environ.get("ACSFLOW_BUILD_JOBS", "")))
    except ValueError:
        return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
            os.cpu_count() or 1)


HELPER_START_S = 1.0
"""**[R]** A helper process's start (Python, numba, the block modules), in the units of
:func:`_cost` (about seconds of CPU; measured 0.6-1 s on the 2-core EPYC)."""


def _cost(source: str) -> dict[str, float]:
    """Estimated seconds of CPU to compile each function of a generated module: about
    0.02 s per line (**[R]**, patterns/F1.yaml's structures: acs.p0 2.7 s for its ~120
    lines, the decision's p0 3.1 s for 30 lines that reach np.interp: rough; session 11:
    18.6 s estimated for F1's build against 21-26 s of CPU measured at load 5-7)."""
    costs, name = {}, None
    for line in source.splitlines():
        if line.startswith("def "):
            name = line[4:line.index("(")]
            costs[name] = 0.3
        elif name and line.startswith("    "):
            costs[name] += 0.02
    return costs


class _Helpers:
    """Helper processes compiling, beside this one, the structure functions of a plan not
    yet built. Every process takes the functions in one order, the costliest first
    (:func:`_cost`), each claiming a function by creating its file in a claims folder
    (``O_EXCL``: one taker), so the work balances itself; this process compiles the glue
    first, then takes its part. None are started when one process would do as well."""

    def __init__(self, build: PlanBuild):
        self.build, self.procs, self.log = build, [], None
        costs = {key: _cost(s["source"]) for key, s in build.structures.items()}
        todo = [(key, name) for key, s in build.structures.items()
                if not os.path.exists(s["path"][:-3] + ".ok")
                for name in s["functions"] if (key, name) not in _CFUNCS]
        self.todo = sorted(todo, key=lambda j: -costs[j[0]].get(j[1], 1.0))
        self.claims = f"{build.base}.claims-{os.getpid()}"
        helpers = min(build_jobs(), len(todo)) - 1
        if helpers < 1 or sum(costs[k].get(n, 1.0) for k, n in todo) < 2 * HELPER_START_S:
            return
        structures = build.structures
        table = [row for key in {k for k, _ in todo} for row in structures[key]["table"]]
        jobs = [(k, structures[k]["path"], structures[k]["table"], structures[k]["functions"],
                 n) for k, n in self.todo]
        try:
            payload = (pickle.dumps({"sys_path": sys.path, "own": _own_modules(table)})
                       + pickle.dumps((self.claims, jobs)))
        except (pickle.PicklingError, TypeError, AttributeError):  # a block made at run
            return  # time, which no new process can name: this process compiles it all
        os.makedirs(self.claims, exist_ok=True)
        self.log = open(build.base + ".jobs.log", "wb")  # noqa: SIM115 - closed in wait()
        for _ in range(helpers):
            proc = subprocess.Popen(
                [sys.executable, "-c",
                 "from acsflow.runtime.compose_build import _helper; _helper()"],
                stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self.log)
            proc.stdin.write(payload)
            proc.stdin.close()
            self.procs.append(proc)

    @property
    def compiled(self) -> bool:
        return bool(self.procs)

    def take_part(self, progress: bool) -> None:
        """Compile here the functions no helper has claimed (all of them without helpers),
        then wait for the helpers."""
        structures = self.build.structures
        if not self.procs:
            for key, s in structures.items():
                _structure_functions(key, s, progress)
            return
        with _ticker(f"acsflow:   {len(self.todo)} functions in {len(self.procs) + 1} "
                     "processes", progress):
            for key, name in self.todo:
                if claim(self.claims, key, name):
                    _structure_functions(key, structures[key], False, [name])
            for proc in self.procs:
                proc.wait()

    def wait(self, kill: bool = False) -> None:
        """Wait for the helpers (what one failed to compile, this process compiles next);
        ``kill``: stop them (this process failed or was interrupted)."""
        try:
            for proc in self.procs:
                if kill:
                    proc.kill()
                proc.wait()
        finally:
            for proc in self.procs:
                if proc.poll() is None:
                    proc.kill()
            if self.log is not None:
                self.log.close()
            shutil.rmtree(self.claims, ignore_errors=True)


def claim(folder: str, key: str, name: str) -> bool:
    """True for the one process that claims function ``name`` of structure ``key``."""
    try:
        os.close(os.open(os.path.join(folder, f"{key}.{name}"),
                         os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        return True
    except FileExistsError:
        return False
    except OSError:  # the folder is gone: the build is over
        return False


def _helper() -> None:
    """A helper process of :class:`_Helpers`: import the blocks of one's own by path, then
    compile every function it claims into numba's cache."""
    from acsflow.runtime.blockmodules import import_module

    context = pickle.load(sys.stdin.buffer)
    sys.path[:] = context["sys_path"]
    for path in context["own"]:
        import_module(path)
    claims, jobs = pickle.load(sys.stdin.buffer)
    for key, path, table, functions, name in jobs:
        if claim(claims, key, name):
            _structure_functions(key, {"path": path, "table": table, "label": key,
                                       "functions": functions}, False, [name])
