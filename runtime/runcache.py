"""The run cache: a run's logged signals on disk, keyed by everything that defines the run.

:func:`run_key` hashes, for a resolved plan:

* every file the loader read (``FlatDiagram.files``: the diagram, its subsystems, a
  subsystem named by a ``$detector`` override wherever it lies, data files such as
  models and curves, imported block modules), by name and content in the order read,
  not by folder: a checkout elsewhere (another worktree, a clean clone) hits the runs
  of this one;
* the build key: the generated loop's structure key (runtime/build.py: the generated
  source and the code of every kernel and helper it reaches), or for a plan the
  generator refuses the block modules' sources and the wiring; and the sources of the
  engine (this folder, runtime/);
* the values: every leaf's parameters per scenario as resolved, its initial state, the
  seeds, dt, steps, integrator and log rate;
* the logged signals kept.

So a changed subsystem file, an override naming another file or a different value misses;
the same inputs hit, however the overrides spelt them. The folder is an argument; its
default (:func:`data_dir`) is per user: ``$ACSFLOW_DATA``, else
``$XDG_CACHE_HOME/acsflow/data`` (``~/.cache/acsflow/data``).
"""

from __future__ import annotations

import glob
import hashlib
import inspect
import os
import sys

import numpy as np

from acsflow.runtime.graph import Plan
from acsflow.runtime.results import Results, atomic_write

ENGINE = os.path.dirname(os.path.abspath(__file__))
CACHE_VERSION = 1


def user_folder(variable: str, name: str) -> str:
    """A per-user default folder: ``$variable`` if set, else ``acsflow/name`` in the
    user's cache folder (``$XDG_CACHE_HOME``, else ``~/.cache``)."""
    given = os.environ.get(variable)
    if given:
        return given
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "acsflow", name)


def data_dir() -> str:
    """Where simulated data are cached by default: $ACSFLOW_DATA, else the user's cache."""
    return user_folder("ACSFLOW_DATA", "data")


def _feed(h, value) -> None:
    """Feed ``value`` (numbers, strings, arrays, and lists/tuples/dicts of them) to ``h``
    so that equal values give equal bytes and different types differ."""
    if isinstance(value, np.ndarray | np.generic):
        a = np.ascontiguousarray(value)
        h.update(f"a{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes() if a.dtype != object else repr(a.tolist()).encode())
    elif isinstance(value, dict):
        h.update(f"d{len(value)}".encode())
        for k in sorted(value, key=str):
            _feed(h, str(k))
            _feed(h, value[k])
    elif isinstance(value, list | tuple):
        h.update(f"l{len(value)}".encode())
        for v in value:
            _feed(h, v)
    else:
        h.update(f"{type(value).__name__}:{value!r}|".encode())


_ENGINE_HASH: list[str] = []


def engine_hash() -> str:
    """Hash of the runtime's sources (the interpreter, the driver, the code generator)."""
    if not _ENGINE_HASH:
        h = hashlib.sha256()
        for path in sorted(glob.glob(os.path.join(ENGINE, "**", "*.py"), recursive=True)):
            with open(path, "rb") as fh:
                h.update(fh.read())
        _ENGINE_HASH.append(h.hexdigest())
    return _ENGINE_HASH[0]


def build_key(plan: Plan) -> str:
    """The structure key of the plan's generated loop (runtime/build.py), or, for a plan
    the generator refuses, a hash of its blocks' modules and its wiring."""
    from acsflow.runtime import build

    if not build.declared_problems(plan):
        return build.paths(plan)[0]
    h = hashlib.sha256()
    for module in sorted({n.block.__module__ for n in plan.nodes}):
        h.update(inspect.getsource(sys.modules[module]).encode())
    _feed(h, [(n.path, n.block.__qualname__, n.inputs, n.kind, n.every) for n in plan.nodes])
    _feed(h, plan.schedule)
    return h.hexdigest()[:20]


def run_key(plan: Plan, keep=()) -> str:
    """What defines the run of ``plan`` and the signals ``keep`` (see the module doc)."""
    from acsflow.runtime.manifest import diagram_hashes

    d = plan.diagram
    h = hashlib.sha256(f"v{CACHE_VERSION}".encode())
    _feed(h, [(os.path.basename(f), digest)
              for f, digest in diagram_hashes(d.files)["files"].items()])
    _feed(h, [build_key(plan), engine_hash()])
    for n in plan.nodes:
        _feed(h, [n.path, d.nodes[n.path].params if n.path in d.nodes else None, n.x0,
                  n.noise])
    _feed(h, [list(d.simulation.seeds), plan.dt, plan.n_steps, d.simulation.integrator,
              plan.log_every, list(keep)])
    return h.hexdigest()


class RunCache:
    """Runs kept in ``folder`` (default :func:`data_dir`) as ``LABEL_KEY.npz``."""

    def __init__(self, folder: str | None = None):
        self.folder = data_dir() if folder is None else folder

    def path(self, plan: Plan, keep, label: str = "run") -> str:
        return os.path.join(self.folder, f"{label}_{run_key(plan, keep)[:16]}.npz")

    def load(self, path: str, keep) -> Results | None:
        """The kept signals of a cached run, or None (absent or damaged: run again)."""
        if not os.path.isfile(path):
            return None
        try:
            with np.load(path, allow_pickle=False) as z:
                return Results(z["time"], {k: z[f"s:{k}"] for k in keep},
                               {k: str(z[f"u:{k}"]) or None for k in keep}, {"cached": path})
        except (OSError, ValueError, KeyError, EOFError):
            return None

    def save(self, path: str, results: Results, keep) -> None:
        """Keep ``results``' signals ``keep`` (KeyError naming a signal not logged)."""
        for k in keep:
            if k not in results.signals:
                raise KeyError(f"{results.meta.get('file', '?')}: no logged signal {k!r}")
        arrays = {f"s:{k}": np.asarray(results.signals[k]) for k in keep}
        arrays.update({f"u:{k}": np.array(str(results.units.get(k) or "")) for k in keep})
        os.makedirs(self.folder, exist_ok=True)
        atomic_write(path, lambda fh: np.savez(fh, time=np.asarray(results.time), **arrays))

    def run(self, sim, keep, label: str = "run", refresh: bool = False, execute=None
            ) -> tuple[Results, str, bool]:
        """(the kept signals of ``sim``'s run, the cache file, True if read from it):
        run by ``execute(sim)`` (default ``sim.run()``) unless cached (``refresh``: run
        again)."""
        path = self.path(sim.plan, keep, label)
        got = None if refresh else self.load(path, keep)
        if got is not None:
            return got, path, True
        results = execute(sim) if execute is not None else sim.run()
        self.save(path, results, keep)
        kept = Results(results.time, {k: results.signals[k] for k in keep},
                       {k: results.units.get(k) for k in keep}, results.meta)
        return kept, path, False
