"""A diagram flattened once: its typed parameter schema and scenarios as values.

``Template(path, registry)`` flattens the file once (runtime/loader.py) keeping, for every
leaf parameter, what its value is made of: a literal, a file or subsystem parameter
(``$name``, through any number of levels), a list of those, or the leaf's own key. A
scenario's overrides are then evaluated on those expressions and only the leaves they
reach are resolved again (units, checks): no re-flattening. Keys that change more than
values (a subsystem named by a parameter, a file parameter, ``simulation.*``, a value in
an inport, the log rate) are *structural*: the scenarios are grouped by their values and
each group is flattened once. Anything else (an unknown key, a bad value, a refused key)
falls back to the full flatten of that scenario, which reports it as before (file, line,
key, the ``--set``/``--batch`` origin), so the results and the errors are those of a
per-scenario flatten, bit for bit.

``template.schema`` lists every key: name, level (top, subsystem, leaf), unit, bounds,
shape (of the default), kind, default. ``template.batch(scenarios)`` returns the
FlatDiagram of all scenarios (as ``load_diagram``, which uses a template for a batch);
the keys are validated once per key set.

:func:`kept` keeps a template per diagram: a later load of the same file (same registry,
duration, imports, extra logs and working folder) reuses it while every file its
flattens read (diagrams, data files, block modules) has the same content (sha256, like
runtime/runcache.py); a changed file gives a new template (a file created since, where
the loader would now find it first, is not looked for). At most :data:`KEPT_MAX`.
"""

from __future__ import annotations

import copy
import hashlib
import os
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from acsflow.runtime import loader
from acsflow.runtime.errors import DiagramError
from acsflow.runtime.loader import UNSET, expr_keys, is_document
from acsflow.runtime.manifest import file_sha256
from acsflow.runtime.params import ParamError, resolve_params
from acsflow.runtime.units import split_quantities


@dataclass(frozen=True)
class ParamSpec:
    """One key a scenario can set: ``level`` top, subsystem or leaf; ``unit``, ``low``,
    ``high`` from the leaf parameters it reaches (the tightest bounds); ``shape`` of its
    default (None: no default); ``structural``: grouped rather than evaluated."""

    key: str
    level: str
    unit: str | None
    low: float | None
    high: float | None
    shape: tuple | None
    kind: str
    default: Any
    structural: bool


def evaluate(expr, overrides: dict):
    """The value of a loader expression under ``overrides`` (UNSET: leave as loaded)."""
    kind = expr[0]
    if kind == "lit":
        return expr[1]
    if kind == "ref":
        return overrides[expr[1]] if expr[1] in overrides else evaluate(expr[2], overrides)
    if kind == "list":
        return [evaluate(e, overrides) for e in expr[1]]
    return UNSET


def same(a, b) -> bool:
    """Exactly the same value (arrays by dtype, shape and bytes; types must match)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.dtype == b.dtype
                and a.shape == b.shape and a.tobytes() == b.tobytes())
    if type(a) is not type(b):
        return False
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(map(same, a, b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    try:
        return bool(a == b)
    except (TypeError, ValueError):
        return False


def _token(value) -> str:
    """A digest of a value, for grouping (collisions only cost a fallback: `same`)."""
    h = hashlib.sha256()

    def feed(v):
        if isinstance(v, np.ndarray):
            h.update(f"a{v.dtype}{v.shape}".encode() + np.ascontiguousarray(v).tobytes())
        elif isinstance(v, list | tuple):
            h.update(f"l{len(v)}".encode())
            for x in v:
                feed(x)
        else:
            h.update(f"{type(v).__name__}{v!r}|".encode())

    feed(value)
    return h.hexdigest()


class _Trace:
    """One flatten with the structural overrides of a group, and what it allows."""

    def __init__(self, result, structural_overrides: dict):
        self.fl, self.sim, self.spec = result
        self.given = structural_overrides
        fl = self.fl
        self.leaf_keys = {p: set().union(*map(expr_keys, ex.values()))
                          for p, ex in fl.leaf_exprs.items()}
        reached = set().union(*self.leaf_keys.values()) if self.leaf_keys else set()
        self.usable = (fl.keys & reached) - fl.structural  # evaluated per scenario
        self.unused = fl.keys - reached - fl.structural  # declared, reaching no leaf
        self.unused -= fl.refused  # set by a parent: an override is an error
        self.usable -= fl.refused
        self.checked: dict[frozenset, bool] = {}

    def known(self, keys: frozenset) -> bool:
        """Every key of a key set is one this trace takes (checked once per key set)."""
        if keys not in self.checked:
            self.checked[keys] = keys <= self.usable | self.unused | set(self.given)
        return self.checked[keys]

    def fits(self, over: dict) -> bool:
        """``over``'s structural values are this trace's (then it is evaluated here)."""
        return all(k in over and same(over[k], v) for k, v in self.given.items()) and \
            not (self.fl.structural - set(self.given)) & over.keys()

    def scenario(self, over: dict):
        """(flattener view, sim, log spec) of ``over``, or None (then flatten it)."""
        nodes = {}
        for path, node in self.fl.nodes.items():
            keys = self.leaf_keys.get(path)
            if not keys or keys.isdisjoint(over):
                nodes[path] = replace(node, params=[dict(node.params[0])])
                continue
            raw = dict(self.fl.leaf_raw[path])
            for name, expr in self.fl.leaf_exprs[path].items():
                value = evaluate(expr, over)
                if value is not UNSET:
                    raw[name] = value
            values, units, bad = split_quantities(node.block, raw)
            if bad:
                return None
            try:
                resolved = resolve_params(node.block, values)
            except ParamError:
                return None
            nodes[path] = replace(node, params=[resolved], param_units=units)
        view = copy.copy(self.fl)
        view.nodes = nodes
        view.top_params = dict(self.fl.top_params)  # as the scenario's flatten has them
        for name, expr in getattr(self.fl.top_params, "exprs", {}).items():
            value = evaluate(expr, over)
            if value is not UNSET:
                view.top_params[name] = value
        return view, self.sim, self.spec


class Template:
    """``path`` flattened once with ``registry`` (see the module doc); ``parsed``: files
    already parsed (shared with the caller's other loads)."""

    def __init__(self, path: str, registry: dict, duration: float | None = None,
                 allow_imports: bool = False, log=(), parsed: dict | None = None):
        self.path, self.registry, self.duration = path, registry, duration
        self.allow_imports, self.log = allow_imports, tuple(log)
        self.parsed = {} if parsed is None else parsed
        self.traces: dict[str, _Trace | None] = {}
        self.read: dict[str, str | None] = {}  # every file a flatten read -> its sha256
        self.base = self._trace({})
        self.fallbacks = 0  # scenarios flattened in full (for tests and measurements)

    def flatten(self, over: dict):
        """The full flatten of one scenario (runtime/loader.py): every check, every error."""
        got = None
        try:
            got = loader._flatten(self.path, self.registry, over, self.duration, self.parsed,
                                  self.allow_imports, self.log)
            return got
        finally:
            self._note_reads(got[0] if got is not None else None)

    def _note_reads(self, fl) -> None:
        """Keep the digest of every file read since the last flatten (diagrams parsed,
        data files, and a finished flatten's block modules)."""
        files = [k if isinstance(k, str) else k[2] for k in list(self.parsed)
                 if isinstance(k, str) or k[0] == "file"]  # loader.read_file_param's keys
        if fl is not None:
            files += fl.files + fl.data_files + fl.modules
        for f in files:
            if f not in self.read:
                self.read[f] = _digest(f)

    def unchanged(self) -> bool:
        """Every file this template's flattens read still has the content they read."""
        return all(_digest(f) == d for f, d in list(self.read.items()))

    def _trace(self, structural: dict) -> _Trace | None:
        key = _token(sorted((k, _token(v)) for k, v in structural.items()))
        if key not in self.traces:
            try:
                self.traces[key] = _Trace(self.flatten(structural), structural)
            except DiagramError:
                self.traces[key] = None  # its scenarios report it in full
        return self.traces[key]

    def scenario(self, over: dict):
        """(flattener, sim, log spec) of one scenario's overrides (``seed`` removed)."""
        if self.base is not None:
            trace = self._trace({k: v for k, v in over.items() if k in self.base.fl.structural})
            if trace is not None and trace.known(frozenset(over)) and trace.fits(over):
                got = trace.scenario(over)
                if got is not None:
                    return got
        self.fallbacks += 1
        return self.flatten(over)

    def batch(self, scenarios):
        """The FlatDiagram of ``scenarios`` (runtime/loader.py load_diagram)."""
        return loader.load_diagram(self.path, self.registry, scenarios, self.duration,
                            self.allow_imports, self.log, template=self)

    @property
    def schema(self) -> tuple[ParamSpec, ...]:
        """Every key a scenario can set (see ParamSpec), sorted."""
        if self.base is None:
            return ()
        fl = self.base.fl
        users: dict[str, list] = {}  # key -> the leaf Params it reaches
        defaults = {f"{p}.{k}": v for p, n in fl.nodes.items() for k, v in n.params[0].items()}
        defaults.update((k, v) for k, v in fl.top_params.items())
        for path, exprs in fl.leaf_exprs.items():
            declared = {q.name: q for q in fl.nodes[path].block.params}
            for name, expr in exprs.items():
                for key in expr_keys(expr):
                    if name in declared:
                        users.setdefault(key, []).append(declared[name])
                stack = [expr]
                while stack:  # the declared values of subsystem parameters on the way
                    e = stack.pop()
                    if e[0] == "ref":
                        if e[2][0] == "lit":
                            defaults.setdefault(e[1], e[2][1])
                        stack.append(e[2])
                    elif e[0] == "list":
                        stack += e[1]
        out = []
        for key in sorted(fl.keys - fl.refused):
            qs = users.get(key, [])
            lows = [q.low for q in qs if q.low is not None]
            highs = [q.high for q in qs if q.high is not None]
            has = key in defaults
            head = key.rpartition(".")[0]
            level = ("top" if "." not in key or key.startswith("simulation.") else
                     "leaf" if head in fl.nodes else "subsystem")
            out.append(ParamSpec(
                key, level, qs[0].unit if qs else None, max(lows) if lows else None,
                min(highs) if highs else None, tuple(np.shape(defaults[key])) if has else None,
                qs[0].kind if qs else "any", defaults.get(key), key in fl.structural))
        return tuple(out)


def _digest(path: str) -> str | None:
    try:
        return file_sha256(path)
    except OSError:
        return None


KEPT_MAX = 8
"""How many templates :func:`kept` keeps (the least recently used go first)."""

_KEPT: dict[tuple, tuple[Template, frozenset]] = {}


def kept(path, registry: dict, duration: float | None = None, allow_imports: bool = False,
         log=()) -> Template:
    """The template of ``path`` kept from an earlier call with the same arguments and
    working folder when the registry holds the same blocks and no file it read changed;
    else a new one, kept (see the module doc). A DiagramBuilder gets a new one."""
    if is_document(path):
        return Template(path, registry, duration, allow_imports, log)
    key = (os.path.abspath(path), id(registry), duration, allow_imports, tuple(log),
           os.getcwd())
    blocks = frozenset(registry.items())
    template, was = _KEPT.pop(key, (None, None))
    if template is None or template.registry is not registry or was != blocks or \
            not template.unchanged():
        template = Template(path, registry, duration, allow_imports, log)
    _KEPT[key] = (template, blocks)
    while len(_KEPT) > KEPT_MAX:
        del _KEPT[next(iter(_KEPT))]
    return template
