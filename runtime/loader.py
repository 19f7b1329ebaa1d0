"""Diagram files into a flat diagram: schema checks, parameters, subsystems, wiring.

A diagram file (``diagrams/*.yaml``) is data only. Its keys::

    schema: 1
    diagram: axis
    description: free text
    imports: [my_blocks.py, some.module]   # block modules of one's own (runtime/blockmodules.py):
                                           # code that runs; under this file's folder only
                                           # unless --allow-imports
    parameters: {inertia: 22.0}          # referenced as $inertia; overridable
    inports:  {command: [motor.command]} # when used as a subsystem: inport -> inputs inside
                                         # ({to: [...], value: v}: its value when run alone)
    outports: {torque: rotor.reaction_torque}
    blocks:
      body: {type: Body1Axis, params: {inertia: $inertia}}
      wheel: {type: wheel.yaml, params: {v_bus: 8.0}}   # a diagram file used as a block
      detect: {type: $detector}          # a subsystem file named by a parameter
    connections:
      - pid.command -> wheel.command
    simulation: {dt: 0.01, duration: 600, integrator: rk4, seed: 1}
    log: {every: 6.0, signals: [body.angle, wheel.torque]}   # or signals: all

Flattening gives every leaf block a path (``wheel/motor``) and resolves subsystem ports to
leaf ports. Every problem is collected with its file, line and key before raising.

Every diagram is flattened as a document (runtime/document.py DiagramDocument): a file
is read into one, and a diagram built in Python (runtime/builder.py) is one, its entries at
the Python file and line of the calls that made them; so both are checked here, the one
place, with one ``file:line`` (a builder may also be a subsystem, and a Block class a
block's ``type``).

Paths in a diagram (subsystem files, file parameters such as ``model:``) are relative to the
file that writes them (a ``--set`` value: to the working folder); one not found there is
looked up in the library, the package's ``diagrams/`` and each folder under it, the same
relative path (:func:`find_file`), so a diagram copied anywhere still finds ``wheel.yaml``,
``detectors/atdnn.yaml`` and ``../../models/yaw.npz``. Not found: the error lists where.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from typing import Any

from acsflow.blocks._core import Block, FileParam
from acsflow.runtime.blockmodules import BlockModuleError, add_blocks
from acsflow.runtime.document import (  # noqa: F401 (PortRef: the loader's names, re-exported)
    SCHEMA,
    TOP_KEYS,
    DiagramDocument,
    FileText,
    PortRef,
    folder_of,
)
from acsflow.runtime.errors import DiagramError, ErrorCollector, Where
from acsflow.runtime.integrators import INTEGRATORS
from acsflow.runtime.params import ParamError, resolve_params, suggest
from acsflow.runtime.units import split_quantities
from acsflow.runtime.yamlfile import LineDict, line_of

SIM_DEFAULTS = {"dt": 0.01, "duration": 10.0, "integrator": "rk4", "seed": 0}
MAX_DEPTH = 16
NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
WIRE = re.compile(r"^\s*([^\s>-][^\s]*)\s*->\s*([^\s]+)\s*$")
LIBRARY = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "diagrams")
"""The package's diagrams: the search path after a diagram's own folder (find_file)."""


def library_folders() -> list[str]:
    """``diagrams/`` and every folder under it, in sorted order."""
    found = []
    for folder, subs, _ in os.walk(LIBRARY):
        subs[:] = sorted(d for d in subs if not d.startswith((".", "_")))
        found.append(folder)
    return found


def find_file(name: str, folder: str) -> tuple[str | None, str]:
    """(the file ``name`` relative to ``folder``, else to the first library folder that
    has it, else None; where it looked, for the error line)."""
    first = os.path.join(folder, name)
    if os.path.isfile(first) or os.path.isabs(name):
        return (first if os.path.isfile(first) else None), first
    for lib in library_folders():
        path = os.path.normpath(os.path.join(lib, name))
        if os.path.isfile(path):
            return path, first
    return None, f"{os.path.abspath(first)}, nor {name} in {LIBRARY}/ or a folder under it"


def is_document(source) -> bool:
    """A diagram document given as such (runtime/document.py: a DiagramBuilder, or a file
    read into one) rather than a path."""
    return isinstance(source, DiagramDocument)


def _texts(value, base: str):
    """``value`` with every string (also inside lists) tagged with ``base``."""
    if isinstance(value, str) and not value.startswith("$"):
        return FileText(value, base)
    if isinstance(value, list):
        return [_texts(v, base) for v in value]
    return value


def read_file_param(fp: FileParam, value, cache: dict) -> dict | str:
    """The parameter values file parameter ``fp`` reads from ``value`` (a path), or a
    one-line complaint. Reads are cached per resolved path and modification time."""
    if not isinstance(value, str):
        return f"file parameter {fp.name!r} takes a path, got {value!r}"
    path, looked = find_file(value, getattr(value, "base", os.getcwd()))
    if not str(value).endswith(fp.ext):
        return (f"file parameter {fp.name!r}: {os.path.normpath(looked)} is not a {fp.ext} "
                "file")
    if path is None:
        return f"file parameter {fp.name!r}: file not found: {os.path.normpath(looked)}"
    path = os.path.normpath(path)
    if os.path.getsize(path) > fp.max_bytes:
        return f"file parameter {fp.name!r}: {path} is larger than {fp.max_bytes} bytes"
    key = ("file", fp.read, path, os.path.getmtime(path))
    if key not in cache:
        try:
            got = fp.read(path)
            cache[key] = dict(got) if isinstance(got, dict) else f"{path}: reader returned no dict"
        except ValueError as exc:
            cache[key] = str(exc).splitlines()[0] if str(exc) else f"{path}: unreadable"
    got = cache[key]
    return got if isinstance(got, str) else {**got, "__path__": path}


@dataclass
class LeafNode:
    """A leaf block of the flattened diagram, with its parameter values per scenario."""

    path: str
    block: type[Block]
    where: Where
    params: list[dict[str, Any]] = field(default_factory=list)  # one dict per scenario
    param_where: dict[str, Where] = field(default_factory=dict)
    param_units: dict[str, str] = field(default_factory=dict)  # "2 V/rad" given (units.py)


@dataclass(frozen=True)
class Wire:
    src: PortRef
    dst: PortRef
    where: Where


@dataclass(frozen=True)
class Simulation:
    dt: float
    duration: float
    integrator: str
    seeds: tuple[int, ...]  # one per scenario


@dataclass(frozen=True)
class LogSpec:
    every_s: float | None  # None: every base step
    signals: tuple[tuple[str, PortRef], ...]  # (result key, leaf port)


@dataclass
class FlatDiagram:
    """A diagram with subsystems expanded: what the graph resolver checks and orders."""

    name: str
    file: str
    nodes: dict[str, LeafNode]
    wires: list[Wire]
    simulation: Simulation
    log: LogSpec
    parameters: dict[str, Any]
    files: tuple[str, ...] = ()  # every file read (diagrams top first, data, imported
    # modules), for the manifest
    data_files: tuple[str, ...] = ()  # every file a file parameter read
    file_reads: dict = field(default_factory=dict)  # leaf path -> ((param, file, Where), ...)

    @property
    def batch(self) -> int:
        return len(self.simulation.seeds)


# --------------------------------------------------------------------------------------
class _FileScope:
    """What one file (at one prefix) exports to its parent after flattening."""

    def __init__(self) -> None:
        self.inports: dict[str, list[PortRef]] = {}
        self.outports: dict[str, PortRef] = {}
        self.broken: set[str] = set()  # declared ports that failed inside: already reported


MISSING = object()
"""The value of a ``$name`` that names no parameter (reported once, where it is used)."""


def _has_missing(value) -> bool:
    return value is MISSING or (isinstance(value, list) and any(map(_has_missing, value)))


class Params(dict):
    """A file's parameter values, with ``exprs``: what each one is made of (a template
    re-evaluates them per scenario, runtime/template.py): ``("lit", value)``, ``("ref",
    key, fallback)`` (the override ``key`` if given, else ``fallback``), ``("list",
    [exprs])`` or ``UNSET`` (absent: the block's default)."""

    exprs: dict


UNSET = ("unset",)


def expr_keys(expr) -> set[str]:
    """The override keys an expression reads."""
    if expr[0] == "ref":
        return {expr[1]} | expr_keys(expr[2])
    if expr[0] == "list":
        return set().union(*map(expr_keys, expr[1]))
    return set()


class _Flattener:
    """One pass over the file tree for one scenario's overrides."""

    def __init__(self, registry: dict[str, type[Block]], overrides: dict[str, Any],
                 parsed: dict | None = None, allow_imports: bool = False):
        self.parsed = {} if parsed is None else parsed  # realpath -> data or DiagramError
        self.allow_imports = allow_imports  # imports: from anywhere (else the file's folder)
        self.modules: list[str] = []  # the files of the imported block modules
        self.registry = dict(registry)  # a copy: a file's imports add to it
        self.bad_imports = False  # then an unknown block type is no news
        self.overrides = overrides
        self.used: set[str] = set()
        self.errors = ErrorCollector()
        self.nodes: dict[str, LeafNode] = {}
        self.wires: list[Wire] = []
        self.scopes: dict[str, _FileScope] = {}
        self.failed: set[str] = set()  # blocks already reported: no follow-up complaints
        self.origins_reported: set[str] = set()  # bad values already reported, by origin
        self.keys: set[str] = set()  # every key --set could take, for suggestions
        self.broken_ports: dict[str, set[str]] = {}  # prefix -> ports reported inside
        self.top: LineDict | None = None
        self.top_file = ""
        self.top_params: dict[str, Any] = {}
        self.top_origins: dict[str, str] = {}
        self.files: list[str] = []  # diagram files read, in order (each once)
        self.data_files: list[str] = []  # files read by file parameters (FileParam)
        self.file_reads: dict[str, list] = {}  # leaf path -> [(param, file, Where)]
        self.leaf_exprs: dict[str, dict] = {}  # leaf path -> {param: expression}
        self.leaf_raw: dict[str, dict] = {}  # leaf path -> its values before resolving
        self.structural: set[str] = set()  # keys that change more than leaf values
        self.refused: set[str] = set()  # subsystem keys its parent sets
        self.traced = False  # inside a leaf's or subsystem's params (expressions kept)

    # ----- helpers -----
    def where(self, file, container, key, path: str) -> Where:
        return Where(file, line_of(container, key), path)

    def is_failed(self, path: str) -> bool:
        """``path`` or a subsystem above it was reported already (or its file is broken)."""
        if "" in self.failed:  # the top file's blocks are unusable
            return True
        parts = path.split("/")
        return any("/".join(parts[:i]) in self.failed for i in range(1, len(parts) + 1))

    def subst(self, value, params, file, container, key, path):
        """Replace ``$name`` by the file's parameter value (recursively in lists); a name
        that is not a parameter of the file is reported here and becomes MISSING."""
        if isinstance(value, str) and value.startswith("$"):
            name = value[1:]
            if name not in params:
                self.errors.add(
                    self.where(file, container, key, path),
                    f"missing parameter {value!r}: {os.path.basename(file)} declares no "
                    f"parameter {name!r}{suggest(name, params)}",
                )
                return MISSING
            if not self.traced:  # a type, an inport value, the log or simulation section
                self.structural |= expr_keys(getattr(params, "exprs", {}).get(name, UNSET))
            return params[name]
        if isinstance(value, list):
            return [self.subst(v, params, file, value, i, path) for i, v in enumerate(value)]
        return value

    def expr_of(self, value, params):
        """The expression of a raw value (``$name``s, lists of them, literals)."""
        if isinstance(value, str) and value.startswith("$"):
            return getattr(params, "exprs", {}).get(value[1:], UNSET)
        if isinstance(value, list):
            return ("list", [self.expr_of(v, params) for v in value])
        return ("lit", value)

    # ----- one file -----
    def load(self, source, prefix: str, given: dict[str, Any], stack: tuple[str, ...],
             where_in_parent: Where | None, given_origins: dict[str, str] | None = None,
             given_exprs: dict | None = None) -> _FileScope | None:
        """Flatten ``source`` (a file, or a document: :func:`is_document`) at ``prefix``; None
        when it cannot be used at all (then the caller marks the block failed: nothing wired
        to it is reported again)."""
        scope = _FileScope()
        if is_document(source):
            file, real = FileText(source.file, source.folder), f"<document {id(source):x}>"
        else:
            file, real = source, os.path.realpath(source)
        if real in stack:
            chain = " -> ".join(os.path.basename(s) for s in (*stack, real))
            self.errors.add(where_in_parent or Where(file, 1, ""),
                            f"subsystem includes itself: {chain}")
            return None
        if len(stack) >= MAX_DEPTH:
            self.errors.add(where_in_parent or Where(file, 1, ""),
                            f"subsystems nested deeper than {MAX_DEPTH} levels")
            return None
        document = source if is_document(source) else self.read(file, real)
        if document is None:
            return None
        data = document.doc
        for where, message in document.problems(file):
            self.errors.add(where, message)
        if not isinstance(data, dict):
            return None
        if prefix == "":
            self.top, self.top_file = data, file
        self.imports(file, data)
        blocks = data.get("blocks", {})
        usable = isinstance(blocks, dict) and bool(blocks)
        params, origins = self.parameters(file, data, prefix, given if usable else {},
                                          where_in_parent, given_origins or {},
                                          given_exprs or {})
        if prefix == "":
            self.top_params, self.top_origins = params, origins
        if not usable:
            if "blocks" in data:
                self.errors.add(self.where(file, data, "blocks", "blocks"),
                                "must be a non-empty mapping of block names to {type, params}")
            else:
                end = getattr(data, "end_line", 1)
                self.errors.add(Where(file, end, "blocks"),
                                f"missing (the file ends at line {end}): a diagram needs a "
                                "non-empty mapping of block names to {type, params}")
            return None  # nothing in this file (or wired to it) can be resolved
        subs: dict[str, _FileScope] = {}
        for name, spec in blocks.items():
            self.block(file, prefix, blocks, name, spec, params, origins, subs,
                       stack + (real,))
        scope.inports = self.inports(file, data, prefix, subs, params)
        for w in self.connections(file, data, prefix, subs):
            self.wires.append(w)
        scope.outports = self.outports(file, data, prefix, subs)
        scope.broken = self.broken_ports.get(prefix, set())
        self.scopes[prefix] = scope
        return scope

    def read(self, file: str, real: str) -> DiagramDocument | None:
        """The document of ``file`` (a subsystem used N times is read once), or None
        (reported)."""
        if os.path.abspath(file) not in self.files:
            self.files.append(os.path.abspath(file))
        if real not in self.parsed:
            try:
                self.parsed[real] = DiagramDocument.read(file)
            except DiagramError as exc:
                self.parsed[real] = exc
        data = self.parsed[real]
        if isinstance(data, DiagramError):
            for w, msg in data.problems:
                self.errors.add(w, msg)
            return None
        return data

    def imports(self, file, data) -> None:
        """``imports: [my_blocks.py, pkg.module]``: their ``BLOCKS`` join the registry (a
        path is relative to this file; runtime/blockmodules.py)."""
        items = data.get("imports", []) or []
        if not isinstance(items, list):
            self.errors.add(self.where(file, data, "imports", "imports"),
                            "must be a list of .py files or module names")
            self.bad_imports = True
            return
        base = folder_of(file)
        for i, spec in enumerate(items):
            try:
                module = add_blocks(self.registry, spec, base,
                                    confine_to=None if self.allow_imports else base)
            except BlockModuleError as exc:
                self.errors.add(self.where(file, items, i, f"imports[{i}]"), str(exc))
                self.bad_imports = True
                continue
            if module and module not in self.modules:
                self.modules.append(module)

    def parameters(self, file, data, prefix, given, where_in_parent, given_origins,
                   given_exprs) -> tuple[dict[str, Any], dict[str, str]]:
        """The file's parameter values and where each came from (``file:line`` of the
        declaration or of the parent's value, or ``--set key``)."""
        declared = data.get("parameters", {}) or {}
        if not isinstance(declared, dict):
            self.errors.add(self.where(file, data, "parameters", "parameters"), "must be a mapping")
            declared = {}
        values = Params((k, _texts(v, folder_of(file))) for k, v in declared.items())
        head = prefix[:-1]
        values.exprs = {k: ("ref", f"{head}.{k}" if head else k, ("lit", v))
                        for k, v in values.items()}
        origins = {k: f"{file}:{line_of(declared, k)}" for k in declared}
        for key, value in given.items():
            if key not in declared:
                self.errors.add(where_in_parent or Where(file, 1, "parameters"),
                                f"{file} has no parameter {key!r}{suggest(key, declared)}")
            values[key] = value
            values.exprs[key] = given_exprs.get(key, ("lit", value))  # the parent's
            if key in given_origins:
                origins[key] = given_origins[key]
        for key in declared:
            cli = f"{head}.{key}" if head else key
            self.keys.add(cli)
            if key in given:
                self.refused.add(cli)
            if cli in self.overrides:
                if key in given:  # the parent sets it: an override here would beat it silently
                    self.errors.add(Where("--set", None, cli),
                                    f"the parent diagram sets {key!r} of {head} "
                                    f"(at {where_in_parent}); override the parent's "
                                    "parameter instead")
                    self.used.add(cli)
                    continue
                values[key] = self.overrides[cli]
                origins[key] = f"--set {cli}"
                self.used.add(cli)
        return values, origins

    def block(self, file, prefix, blocks, name, spec, params, origins, subs, stack) -> None:
        path = f"{prefix}{name}"
        here = self.where(file, blocks, name, f"blocks.{name}")
        if not isinstance(name, str) or not NAME.match(name):
            self.errors.add(here, "block names are letters, digits and _ (no leading digit)")
            self.failed.add(path)
            return
        if not isinstance(spec, dict) or "type" not in spec:
            self.errors.add(here, "a block is a mapping with a 'type' (and optional 'params')")
            self.failed.add(path)
            return
        for key in spec:
            if key not in ("type", "params"):
                self.errors.add(self.where(file, spec, key, f"blocks.{name}.{key}"),
                                f"unknown key{suggest(str(key), ('type', 'params'))}")
        given = spec.get("params", {}) or {}
        if not isinstance(given, dict):
            self.errors.add(self.where(file, spec, "params", f"blocks.{name}.params"),
                            "must be a mapping of parameter names to values")
            given = {}
        base = folder_of(file)
        self.traced = True
        values = {
            k: self.subst(_texts(v, base), params, file, given, k, f"blocks.{name}.params.{k}")
            for k, v in given.items()
        }
        self.traced = False
        exprs = {k: self.expr_of(_texts(v, base), params) for k, v in given.items()}
        # where each value came from: a $name carries its parameter's origin
        value_origins = {k: origins[v[1:]] for k, v in given.items()
                         if isinstance(v, str) and v.startswith("$") and v[1:] in origins}
        for k, v in given.items():  # a list of $names: the origin of its first bad item
            if k not in value_origins and isinstance(v, list):
                bad = [e[1:] for e in v if isinstance(e, str) and e.startswith("$")
                       and e[1:] in origins and not _finite_number(params.get(e[1:]))]
                if bad:
                    value_origins[k] = origins[bad[0]]
        kind, folder = spec["type"], getattr(file, "base", os.path.dirname(file))
        if isinstance(kind, str) and kind.startswith("$"):  # a subsystem named by a parameter:
            kind = self.subst(kind, params, file, spec, "type", f"blocks.{name}.type")
            folder = getattr(kind, "base", os.getcwd())  # relative to the file that wrote it
            if kind is MISSING:
                self.failed.add(path)
                return
        if isinstance(kind, str) and kind.endswith((".yaml", ".yml")):
            sub, looked = find_file(kind, folder)
            if sub is None:
                self.errors.add(self.where(file, spec, "type", f"blocks.{name}.type"),
                                f"subsystem file not found: {looked}")
                self.failed.add(path)
                return
            kind = sub
        if isinstance(kind, str) and kind.endswith((".yaml", ".yml")) or is_document(kind):
            value_origins = {k: value_origins.get(k, f"{file}:{line_of(given, k)}")
                             for k in values}
            scope = self.load(kind, f"{path}/", values, stack, here, value_origins, exprs)
            if scope is None:
                self.failed.add(path)
            else:
                subs[name] = scope
            return
        if isinstance(kind, type) and issubclass(kind, Block):
            block = kind  # a builder's class, registered or not
        else:
            block = self.registry.get(kind) if isinstance(kind, str) else None
        if block is None:
            if not self.bad_imports:
                self.errors.add(self.where(file, spec, "type", f"blocks.{name}.type"),
                                f"unknown block type {kind!r}{suggest(str(kind), self.registry)}")
            self.failed.add(path)
            return
        param_where = {
            k: self.where(file, given, k, f"blocks.{name}.params.{k}") for k in given
        }
        for q in block.params:
            cli = f"{path}.{q.name}"
            self.keys.add(cli)
            exprs[q.name] = ("ref", cli, exprs.get(q.name, UNSET))
            if cli in self.overrides:  # reported at the block, naming the --set
                values[q.name] = self.overrides[cli]
                base = param_where.get(q.name, here)
                param_where[q.name] = Where(base.file, base.line, f"blocks.{name}.params.{q.name}")
                value_origins[q.name] = f"--set {cli}"
                self.used.add(cli)
        if any(_has_missing(v) for v in values.values()):
            self.failed.add(path)  # a missing $name: reported where it is used
            return
        for fp in block.files:  # another file is another set of values: re-flattened
            self.structural |= {f"{path}.{fp.name}"} | expr_keys(exprs.pop(fp.name, UNSET))
        before = set(values)
        if not self.fill_files(block, values, param_where, here, path):
            return
        self.structural |= {f"{path}.{k}" for k in set(values) - before}  # a file's
        self.leaf_exprs[path], self.leaf_raw[path] = exprs, dict(values)
        values, units, bad = split_quantities(block, values)  # k: "2 V/rad" (units.py)
        for key, msg in bad.items():
            self.bad_value(key, msg, value_origins, param_where.get(key, here))
        if bad:
            self.failed.add(path)
            return
        try:
            resolved = resolve_params(block, values)
        except ParamError as exc:
            self.failed.add(path)
            bad = re.search(r"parameter '([^']+)'", str(exc))
            key = bad.group(1) if bad else ""
            self.bad_value(key, str(exc), value_origins, param_where.get(key, here))
            return
        self.nodes[path] = LeafNode(path, block, here, [resolved], param_where, units)

    def bad_value(self, key, message, value_origins, where) -> None:
        """Report a bad parameter value once per origin, however many blocks use it."""
        origin = value_origins.get(key)
        if origin is not None:
            if origin in self.origins_reported:
                return
            self.origins_reported.add(origin)
            message = f"{message} (value from {origin})"
        self.errors.add(where, message)

    def fill_files(self, block, values, param_where, here, path) -> bool:
        """Replace each file parameter of ``block`` in ``values`` by the values its file
        fills in (FileParam); False (reported) on a bad file or a value set twice."""
        ok = True
        for fp in block.files:
            cli = f"{path}.{fp.name}"
            if cli in self.overrides:
                values[fp.name] = self.overrides[cli]
                param_where[fp.name] = Where("--set", None, cli)
                self.used.add(cli)
            if fp.name not in values:
                continue
            where = param_where.get(fp.name, here)
            got = read_file_param(fp, values.pop(fp.name), self.parsed)
            if isinstance(got, str):
                if got not in self.origins_reported:  # one line per bad file, however
                    self.origins_reported.add(got)  # many blocks read it
                    self.errors.add(where, got)
                ok = False
                continue
            source = got.pop("__path__")
            if source not in self.data_files:
                self.data_files.append(source)
            self.file_reads.setdefault(path, []).append((fp.name, source, where))
            for key, value in got.items():
                if key in values:
                    self.errors.add(param_where.get(key, where),
                                    f"parameter {key!r} is set both here and by file "
                                    f"parameter {fp.name!r} ({source})")
                    ok = False
                values[key] = value
                param_where.setdefault(key, where)
        if not ok:
            self.failed.add(path)
        return ok

    def endpoint(self, file, container, key, path, text, prefix, subs, side) -> list[PortRef]:
        """Resolve ``block.port`` in this file to leaf ports (one, or several for inports)."""
        here = self.where(file, container, key, path)
        if not isinstance(text, str) or "." not in text:
            self.errors.add(here, f"expected 'block.port', got {text!r}")
            return []
        name, _, port = text.rpartition(".")
        if self.is_failed(f"{prefix}{name}"):
            return []  # its block (or this file's blocks) were reported already
        if name in subs:
            scope = subs[name]
            table = scope.outports if side == "src" else scope.inports
            if port in scope.broken:
                return []  # the port exists but failed inside: reported there
            if port not in table:
                kind = "outport" if side == "src" else "inport"
                self.errors.add(here, f"subsystem {name!r} has no {kind} {port!r}"
                                      f"{suggest(port, table)}")
                return []
            found = table[port]
            return [found] if isinstance(found, PortRef) else list(found)
        node = self.nodes.get(f"{prefix}{name}")
        if node is None:
            known = [n[len(prefix):] for n in self.nodes if n.startswith(prefix)] + list(subs)
            self.errors.add(here, f"unknown block {name!r}{suggest(name, known)}")
            return []
        ports = node.block.outputs if side == "src" else node.block.inputs
        names = [p.name for p in ports]
        if port not in names:
            kind = "output" if side == "src" else "input"
            self.errors.add(here, f"{node.block.__name__} {name!r} has no {kind} {port!r}"
                                  f"{suggest(port, names)} (it has: {', '.join(names) or 'none'})")
            return []
        return [PortRef(node.path, port)]

    def connections(self, file, data, prefix, subs) -> list[Wire]:
        conns = data.get("connections", []) or []
        if not isinstance(conns, list):
            self.errors.add(self.where(file, data, "connections", "connections"),
                            "must be a list of 'a.port -> b.port' strings")
            return []
        wires = []
        for i, text in enumerate(conns):
            key = f"connections[{i}]"
            here = self.where(file, conns, i, key)
            m = WIRE.match(text) if isinstance(text, str) else None
            if not m:
                self.errors.add(here, f"expected 'a.port -> b.port', got {text!r}")
                continue
            srcs = self.endpoint(file, conns, i, key, m.group(1), prefix, subs, "src")
            dsts = self.endpoint(file, conns, i, key, m.group(2), prefix, subs, "dst")
            wires += [Wire(s, d, here) for s in srcs for d in dsts]
        return wires

    def inports(self, file, data, prefix, subs, params) -> dict[str, list[PortRef]]:
        """``name: [targets]`` or ``name: {to: [targets], value: v}``.

        Run as the top-level diagram, a file's inports are driven by constants (``value``,
        default 0), so a subsystem file can be checked and simulated on its own.
        """
        table = data.get("inports", {}) or {}
        if not isinstance(table, dict):
            self.errors.add(self.where(file, data, "inports", "inports"), "must be a mapping")
            return {}
        out = {}
        for name, spec in table.items():
            value = 0.0
            container, targets = table, spec
            if isinstance(spec, dict):
                for key in spec:
                    if key not in ("to", "value"):
                        self.errors.add(self.where(file, spec, key, f"inports.{name}.{key}"),
                                        f"unknown key{suggest(str(key), ('to', 'value'))}")
                value = self.subst(spec.get("value", 0.0), params, file, spec, "value",
                                   f"inports.{name}.value")
                container, targets = spec, spec.get("to", [])
            if not isinstance(targets, list):
                targets = [targets]
            else:
                container = targets
            refs = []
            for j, t in enumerate(targets):
                key = j if container is targets else name
                refs += self.endpoint(file, container, key, f"inports.{name}", t, prefix, subs,
                                      "dst")
            out[str(name)] = refs
            if not refs:
                self.mark_broken(prefix, name)
            if prefix == "" and refs:
                self.inport_source(file, table, name, value, refs)
        return out

    def inport_source(self, file, table, name, value, refs) -> None:
        """A Constant driving a top-level inport (path ``inports/<name>``)."""
        constant = self.registry.get("Constant")
        here = self.where(file, table, name, f"inports.{name}")
        if _has_missing(value):
            return
        if constant is None:
            self.errors.add(here, "running a subsystem alone needs the Constant block")
            return
        plain, units, bad = split_quantities(constant, {"value": value})  # "0 N*m"
        try:
            if bad:
                raise ParamError(bad["value"])
            values = resolve_params(constant, plain)
        except ParamError as exc:
            self.errors.add(here, str(exc))
            return
        path = f"inports/{name}"
        self.nodes[path] = LeafNode(path, constant, here, [values], {"value": here}, units)
        self.wires.extend(Wire(PortRef(path, "y"), r, here) for r in refs)

    def outports(self, file, data, prefix, subs) -> dict[str, PortRef]:
        table = data.get("outports", {}) or {}
        if not isinstance(table, dict):
            self.errors.add(self.where(file, data, "outports", "outports"), "must be a mapping")
            return {}
        out = {}
        for name, src in table.items():
            refs = self.endpoint(file, table, name, f"outports.{name}", src, prefix, subs, "src")
            if refs:
                out[str(name)] = refs[0]
            else:
                self.mark_broken(prefix, name)
        return out

    def mark_broken(self, prefix, port) -> None:
        """A declared port of the file at ``prefix`` that did not resolve (reported)."""
        self.broken_ports.setdefault(prefix, set()).add(str(port))

    # ----- top-level sections -----
    def simulation(self, file, data, duration=None) -> tuple[float, float, str, int]:
        sim = data.get("simulation", {}) or {}
        if not isinstance(sim, dict):
            self.errors.add(self.where(file, data, "simulation", "simulation"), "must be a mapping")
            sim = {}
        for key in sim:
            if key not in SIM_DEFAULTS:
                self.errors.add(self.where(file, sim, key, f"simulation.{key}"),
                                f"unknown key{suggest(str(key), SIM_DEFAULTS)}")
        got, where, note = {}, {}, dict.fromkeys(SIM_DEFAULTS, "")
        for key, default in SIM_DEFAULTS.items():
            raw = sim.get(key, default)
            value = self.subst(raw, self.top_params, file, sim, key, f"simulation.{key}")
            where[key] = self.where(file, sim, key, f"simulation.{key}")
            cli = f"simulation.{key}"
            self.keys.add(cli)
            self.structural.add(cli)
            if cli in self.overrides:
                value = self.overrides[cli]
                note[key] = f" (value from --set {cli})"
                self.used.add(cli)
            elif isinstance(raw, str) and raw[1:] in self.top_origins:
                origin = self.top_origins[raw[1:]]
                if origin in self.origins_reported:  # that value was reported already
                    value = MISSING
            got[key] = value
        if duration is not None:
            got["duration"] = duration
        for key in SIM_DEFAULTS:
            if got[key] is MISSING:
                got[key] = SIM_DEFAULTS[key]
                where[key] = None
        for key in ("dt", "duration"):
            v = got[key]
            if not _positive_finite(v):
                if where[key] is not None:
                    self.errors.add(where[key], "must be a positive finite number of seconds, "
                                                f"got {v!r}{note[key]}")
                got[key] = SIM_DEFAULTS[key]
        if where["integrator"] is not None and got["integrator"] not in tuple(INTEGRATORS):
            names = " or ".join(repr(name) for name in INTEGRATORS)  # any YAML value
            self.errors.add(where["integrator"],
                            f"must be {names}, got {got['integrator']!r}{note['integrator']}")
        seed = got["seed"]
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            if where["seed"] is not None:
                self.errors.add(where["seed"], f"must be a non-negative integer, got {seed!r}"
                                               f"{note['seed']}")
            got["seed"] = 0
        if got["duration"] / got["dt"] > 5e9:
            self.errors.add(self.where(file, sim, "duration", "simulation.duration"),
                            "more than 5e9 steps: raise dt or shorten the run")
        return float(got["dt"]), float(got["duration"]), got["integrator"], int(got["seed"])

    def resolve_signal(self, text: str) -> PortRef | str | None:
        """A logged signal ``a/b.port`` (leaf or subsystem outport), a complaint, or None
        when the block has already been reported."""
        if not isinstance(text, str) or "." not in text:
            return f"expected 'block.port', got {text!r}"
        path, _, port = text.rpartition(".")
        if self.is_failed(path):
            return None
        node = self.nodes.get(path)
        if node is not None:
            names = [o.name for o in node.block.outputs]
            if port in names:
                return PortRef(path, port)
            return f"{node.block.__name__} {path!r} has no output {port!r}{suggest(port, names)}"
        scope = self.scopes.get(f"{path}/")
        if scope is not None:
            if port in scope.outports:
                return scope.outports[port]
            if port in scope.broken:
                return None
            return f"subsystem {path!r} has no outport {port!r}{suggest(port, scope.outports)}"
        known = list(self.nodes) + [p[:-1] for p in self.scopes if p]
        return f"unknown block {path!r}{suggest(path, known)}"

    def probed(self, spec: LogSpec, patterns) -> LogSpec:
        """``spec`` with the signals ``patterns`` name (``--log``) added: a name as in
        ``log.signals``, or a glob over every leaf output and subsystem outport."""
        import fnmatch

        out, seen = list(spec.signals), {key for key, _ in spec.signals}
        names = None
        for text in patterns:
            if not any(c in text for c in "*?["):
                ref = self.resolve_signal(text)
                if isinstance(ref, str):
                    self.errors.add(Where("--log", None, text), ref)
                elif ref is not None and text not in seen:
                    seen.add(text)
                    out.append((text, ref))
                continue
            if names is None:
                names = [f"{p}.{o.name}" for p, n in self.nodes.items() for o in n.block.outputs]
                names += [f"{p[:-1]}.{o}" for p, sc in self.scopes.items() if p
                          for o in sc.outports]
            found = [n for n in names if fnmatch.fnmatchcase(n, text)]
            if not found:
                self.errors.add(Where("--log", None, text), "no signal matches (block.port, "
                                "subsystem/block.port or a subsystem's outport)")
            for name in found:
                ref = self.resolve_signal(name)
                if isinstance(ref, PortRef) and name not in seen:
                    seen.add(name)
                    out.append((name, ref))
        return LogSpec(spec.every_s, tuple(out))

    def log(self, file, data) -> LogSpec:
        spec = data.get("log", {}) or {}
        if not isinstance(spec, dict):
            self.errors.add(self.where(file, data, "log", "log"), "must be a mapping")
            spec = {}
        for key in spec:
            if key not in ("every", "signals"):
                self.errors.add(self.where(file, spec, key, f"log.{key}"),
                                f"unknown key{suggest(str(key), ('every', 'signals'))}")
        every = self.subst(spec.get("every"), self.top_params, file, spec, "every", "log.every")
        if every is MISSING:
            every = None
        if every is not None and not _positive_finite(every):
            self.errors.add(self.where(file, spec, "every", "log.every"),
                            f"must be a positive number of seconds, got {every!r}")
            every = None
        signals = spec.get("signals", "all")
        out: list[tuple[str, PortRef]] = []
        if signals == "all":
            for path, node in self.nodes.items():
                out += [(f"{path}.{o.name}", PortRef(path, o.name)) for o in node.block.outputs]
        elif isinstance(signals, list):
            seen = set()
            for i, text in enumerate(signals):
                ref = self.resolve_signal(text)
                if ref is None:
                    continue
                if isinstance(ref, str):
                    self.errors.add(self.where(file, signals, i, f"log.signals[{i}]"), ref)
                elif text not in seen:
                    seen.add(text)
                    out.append((text, ref))
        else:
            self.errors.add(self.where(file, spec, "signals", "log.signals"),
                            "must be a list of 'block.port' or the word all")
        return LogSpec(float(every) if every is not None else None, tuple(out))


def _finite_number(value) -> bool:
    """A plain finite int or float (not a bool); an int beyond float64 is not."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # a YAML int of hundreds of digits
        return False


def _positive_finite(value) -> bool:
    """A number > 0 that is finite as a float64 (YAML ints may be far beyond 1e308)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(float(value)) and value > 0
    except OverflowError:
        return False


def _flatten(path, registry, overrides, duration, parsed=None, allow_imports=False, probes=()):
    fl = _Flattener(registry, overrides, parsed, allow_imports)
    if fl.load(path, "", {}, (), None) is None:
        fl.failed.add("")  # reported: no follow-ups about its blocks or overrides
    sim = (SIM_DEFAULTS["dt"], SIM_DEFAULTS["duration"], "rk4", 0)
    log = LogSpec(None, ())
    if fl.top is not None:
        sim = fl.simulation(fl.top_file, fl.top, duration)
        log = fl.probed(fl.log(fl.top_file, fl.top), probes)
    for key in overrides if "" not in fl.failed else ():
        if key not in fl.used:
            fl.errors.add(Where("--set", None, key),
                          f"nothing in the diagram takes this parameter{suggest(key, fl.keys)}")
    fl.errors.raise_if_any()
    return fl, sim, log


def load_diagram(
    path,
    registry: dict[str, type[Block]],
    scenarios: list[dict[str, Any]] | None = None,
    duration: float | None = None,
    allow_imports: bool = False,
    log: tuple[str, ...] = (),
    template=None,
) -> FlatDiagram:
    """Load and flatten ``path`` (a diagram file, or a DiagramBuilder: runtime/builder.py);
    ``scenarios`` are per-scenario overrides (``--set`` keys).
    ``allow_imports``: a file's ``imports:`` may name modules outside its folder.
    ``log``: signals to log besides the file's ``log.signals`` (``acsflow run --log``:
    ``block.port`` or a glob such as ``wheel.*`` or ``*/rotor.*``).

    An override key is ``name`` (a top-level diagram parameter), ``sub.name`` (a
    subsystem's parameter), ``path/block.param`` (a leaf parameter), ``simulation.dt``
    etc., or ``seed`` (the scenario's noise seed).

    With ``template`` (runtime/template.py: the Simulator passes one for a batch) several
    scenarios are evaluated on one flatten; without it each scenario is flattened.
    """
    scenarios = scenarios or [{}]
    probes = tuple(log)
    parsed: dict = {}  # files parsed once for all scenarios (the loader never mutates them)
    first = None
    seeds = []
    for i, over in enumerate(scenarios):
        over = dict(over)
        seed = over.pop("seed", None)
        try:
            fl, sim, spec = template.scenario(over) if template is not None else _flatten(
                path, registry, over, duration, parsed, allow_imports, probes)
        except DiagramError as exc:
            exc.scenario = i  # the caller can say which --batch/--grid item it was
            raise
        seeds.append(sim[3] if seed is None else seed)
        if first is None:
            first = (fl, sim, spec)
            continue
        fl0, sim0, _ = first
        if list(fl.nodes) != list(fl0.nodes) or fl.wires != fl0.wires or sim[:3] != sim0[:3]:
            raise DiagramError([(Where(fl.top_file, None, f"scenario {i}"),
                                 "batched scenarios must share the diagram's structure and step")])
        for p, node in fl.nodes.items():
            fl0.nodes[p].params.append(node.params[0])
    fl, sim, spec = first
    path = str(fl.top_file)
    name = fl.top.get("diagram", os.path.basename(path)) if fl.top else os.path.basename(path)
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise DiagramError([(Where("--batch", None, "seed"),
                                 f"seeds are integers >= 0, got {s!r}")])
    return FlatDiagram(
        name=str(name),
        file=path,
        nodes=fl.nodes,
        wires=fl.wires,
        simulation=Simulation(sim[0], sim[1], sim[2], tuple(int(s) for s in seeds)),
        log=spec,
        parameters=fl.top_params,
        files=tuple(fl.files + fl.data_files + fl.modules),
        data_files=tuple(fl.data_files),
        file_reads={k: tuple(v) for k, v in fl.file_reads.items()},
    )
