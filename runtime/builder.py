"""A diagram built in Python: the same document a diagram file holds, and the same checks.

::

    b = DiagramBuilder("axis", folder="diagrams")
    inertia = b.parameter("inertia", 22.0)             # "$inertia": overridable (--set)
    body = b.add("body", "Body1Axis", params={"inertia": inertia})
    wheel = b.add("wheel", "wheel.yaml")               # a subsystem file (or another builder)
    b.connect(wheel.out("torque"), body.inp("torque"))  # or b.connect("wheel.torque", ...)
    b.inport("command", "wheel.command")
    b.outport("angle", body.out("angle"))
    b.simulation(dt=0.01, duration=600.0)
    b.log("body.angle", every=6.0)
    flat = b.build(REGISTRY)                           # the FlatDiagram load_diagram gives
    text = b.to_yaml()                                 # a file that loads to the same diagram

A builder records its calls as the document a diagram file parses into (it is a
runtime/document.py DiagramDocument: yamlfile's LineDict/LineList), each entry at the file
and line of the call that made it; a file read with :meth:`DiagramBuilder.from_file` (or
the loader's DiagramDocument.read) is the same document at its own lines. Either way the
loader (runtime/loader.py) is the one place that checks it: every problem is collected and
named ``file:line: key`` (for a builder: the Python file and line of the ``add``/``connect``
call), and graph.resolve then checks shapes, units, drivers, rates and loops. Nothing is
checked here, so a mistake made in Python reads exactly as the same mistake in a file.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np
import yaml

from acsflow.blocks._core import Block
from acsflow.blocks.registry import REGISTRY
from acsflow.runtime.document import SCHEMA, TOP_KEYS, DiagramDocument, PortRef
from acsflow.runtime.loader import FlatDiagram, load_diagram
from acsflow.runtime.yamlfile import FLOAT_EXPONENT, LineDict, LineList


@dataclass(frozen=True)
class BlockHandle:
    """What :meth:`DiagramBuilder.add` returns: the block's name and its ports."""

    name: str

    def out(self, port: str) -> PortRef:
        """The output (or subsystem outport) ``port``."""
        return PortRef(self.name, port)

    def inp(self, port: str) -> PortRef:
        """The input (or subsystem inport) ``port``."""
        return PortRef(self.name, port)


def _plain(value):
    """``value`` as diagram data: numpy arrays and tuples as lists, numpy scalars as
    numbers, ports as ``block.port`` (a Block class or a builder stays itself: to_yaml
    names it)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, PortRef):
        return str(value)
    return value


def _at(value, line: int | None):
    """``value`` with every mapping and list as LineDict/LineList at ``line`` (where the
    loader's errors point)."""
    if isinstance(value, dict):
        out = LineDict((k, _at(v, line)) for k, v in value.items())
        out.lines, out.line = dict.fromkeys(out, line), line
        return out
    if isinstance(value, list):
        out = LineList(_at(v, line) for v in value)
        out.lines, out.line = [line] * len(out), line
        return out
    return value


class DiagramBuilder(DiagramDocument):
    """A diagram described call by call: a DiagramDocument (runtime/document.py) whose
    entries sit at the lines of the calls; :meth:`build` flattens and checks it (the
    loader's FlatDiagram), :meth:`to_yaml` writes it as a diagram file.

    ``folder``: where relative paths (subsystem files, file parameters, imports) start,
    as a file's own folder does for a diagram file (default: the working folder).
    ``header``: comment lines written above the file (:meth:`to_yaml`)."""

    def __init__(self, name: str, description: str | None = None, *, folder: str | None = None,
                 header: str = ""):
        file, line = self._caller()
        super().__init__(file, os.path.abspath(folder or os.getcwd()),
                         _at({"schema": SCHEMA, "diagram": name}, line))
        self.header = header
        self.notes: dict[tuple[str, str | None], str] = {}  # (section, key) -> comment
        if description is not None:
            self._set("description", description)

    @property
    def name(self) -> str:
        return str(self.doc.get("diagram", os.path.basename(self.file)))

    # ----- reading a file -----
    @classmethod
    def from_file(cls, path: str) -> DiagramBuilder:
        """The builder a diagram file stands for (its document at its own lines); a file
        that cannot be parsed raises the loader's one-line DiagramError."""
        read = DiagramDocument.read(path)
        out = cls.__new__(cls)
        DiagramDocument.__init__(out, read.file, read.folder, read.doc)
        out.header, out.notes = "", {}
        return out

    # ----- the calls -----
    def _caller(self) -> tuple[str, int | None]:
        """The file and line of the call into this builder from outside this module."""
        frame = sys._getframe(1)
        while frame is not None and frame.f_code.co_filename == __file__:
            frame = frame.f_back
        if frame is None:
            return "<builder>", None
        return frame.f_code.co_filename, frame.f_lineno

    def _line(self) -> int | None:
        file, line = self._caller()
        return line if file == self.file else None

    def _set(self, key: str, value) -> None:
        self.doc[key] = _at(_plain(value), self._line())
        self.doc.lines[key] = self._line()

    def _section(self, key: str, kind: type):
        if key not in self.doc:
            self._set(key, kind())
        return self.doc[key]

    def _put(self, key: str, name: str, value) -> None:
        table = self._section(key, dict)
        line = self._line()
        table[name] = _at(_plain(value), line)
        table.lines[name] = line

    def imports(self, *modules: str) -> None:
        """Block modules of one's own (``imports:``; runtime/blockmodules.py)."""
        if not modules:
            return
        items = self._section("imports", list)
        for m in modules:
            items.append(m)
            items.lines.append(self._line())

    def parameter(self, name: str, value, note: str | None = None) -> str:
        """Declare the diagram parameter ``name`` (overridable as ``--set name=...``);
        returns ``"$name"``, the value that refers to it."""
        self._put("parameters", name, value)
        if note:
            self.notes[("parameters", name)] = note
        return f"${name}"

    def add(self, name: str, kind: str | type[Block] | DiagramBuilder,
            params: dict[str, Any] | None = None, rate: float | str | None = None
            ) -> BlockHandle:
        """Add block ``name``: a block type (its registry name or class), a subsystem file
        (``wheel.yaml``, relative to ``folder``) or another builder; ``params`` as in a
        file (``$name`` for a diagram parameter); ``rate``: the period (s) of a discrete
        block whose period is a parameter (its ``Rate.discrete("param")``)."""
        params = dict(params or {})
        if rate is not None:
            cls = REGISTRY.get(kind) if isinstance(kind, str) else kind
            period = getattr(getattr(cls, "rate", None), "period", None)
            if not isinstance(period, str):
                raise TypeError(f"add({name!r}): rate= needs a block class whose period is a "
                                "parameter")
            params[period] = rate
        spec: dict[str, Any] = {"type": kind}  # a class stays itself: registered or not
        if params:
            spec["params"] = params
        self._put("blocks", name, spec)
        return BlockHandle(name)

    def connect(self, src: str | PortRef, dst: str | PortRef) -> None:
        """Wire output ``src`` (``block.port``) to input ``dst``."""
        items = self._section("connections", list)
        items.append(f"{src} -> {dst}")
        items.lines.append(self._line())

    def inport(self, name: str, *targets: str | PortRef, value=None) -> None:
        """Inport ``name`` (when used as a subsystem) drives ``targets``; ``value``: what
        drives them when this diagram runs alone (default 0)."""
        to = [str(t) for t in targets]
        self._put("inports", name, to if value is None else {"to": to, "value": value})

    def outport(self, name: str, src: str | PortRef) -> None:
        """Outport ``name`` (when used as a subsystem) is output ``src``."""
        self._put("outports", name, str(src))

    def simulation(self, dt: float | str | None = None, duration: float | str | None = None,
                   integrator: str | None = None, seed: int | str | None = None,
                   note: str | None = None) -> None:
        """The base step (s), duration (s), integrator and noise seed; unset: the
        loader's defaults (loader.SIM_DEFAULTS)."""
        given = {"dt": dt, "duration": duration, "integrator": integrator, "seed": seed}
        for key, value in given.items():
            if value is not None:
                self._put("simulation", key, value)
        if note:
            self.notes[("simulation", None)] = note

    def log(self, *signals: str | PortRef, every: float | str | None = None) -> None:
        """Log ``signals`` (``block.port``, ``sub/block.port``, a subsystem's outport, or
        the single word ``"all"``) every ``every`` seconds (None: every base step)."""
        if every is not None:
            self._put("log", "every", every)
        if signals == ("all",):
            self._put("log", "signals", "all")
            return
        if not signals:
            return  # no list: every output, as a file without log.signals
        spec = self._section("log", dict)
        if not isinstance(spec.get("signals"), list):
            spec["signals"] = _at([], self._line())
            spec.lines["signals"] = self._line()
        for s in signals:
            spec["signals"].append(str(s))
            spec["signals"].lines.append(self._line())

    # ----- results -----
    def build(self, registry: dict[str, type[Block]] | None = None,
              scenarios: list[dict[str, Any]] | None = None, duration: float | None = None,
              allow_imports: bool = False, log: tuple[str, ...] = ()) -> FlatDiagram:
        """The flattened, checked diagram (arguments as :func:`loader.load_diagram`;
        ``registry`` defaults to the block library)."""
        return load_diagram(self, REGISTRY if registry is None else registry, scenarios,
                            duration, allow_imports, log)

    def to_yaml(self) -> str:
        """This diagram as a diagram file's text (sections in the schema's order; block
        specs, inports and simulation on one line each). A builder used as a subsystem is
        written as ``NAME.yaml`` (:meth:`save` writes it beside)."""
        lines = [f"# {c}".rstrip() for c in self.header.splitlines()]
        for key in sorted(self.doc, key=lambda k: TOP_KEYS.index(k) if k in TOP_KEYS else 99):
            value = self._yaml_data(key)
            if key in ("parameters", "inports", "outports", "blocks") and value:
                lines.append(f"{key}:")
                lines += [self._noted(f"  {k}: {_flow(v)}", key, k) for k, v in value.items()]
            elif key == "connections" and value:
                lines.append(f"{key}:")
                lines += [f"  - {_flow(v)}" for v in value]
            elif key == "log" and isinstance(value, dict) and value:
                lines.append("log:")
                for k, v in value.items():
                    if isinstance(v, list):
                        lines.append(f"  {k}:")
                        lines += [f"    - {_flow(s)}" for s in v]
                    else:
                        lines.append(f"  {k}: {_flow(v)}")
            else:
                lines.append(self._noted(f"{key}: {_flow(value)}", key, None))
        return "\n".join(lines) + "\n"

    def save(self, path: str) -> str:
        """Write :meth:`to_yaml` to ``path`` and each builder used as a subsystem to
        ``NAME.yaml`` beside it; returns ``path``."""
        folder = os.path.dirname(os.path.abspath(path))
        for spec in (self.doc.get("blocks") or {}).values():
            kind = spec.get("type") if isinstance(spec, dict) else None
            if isinstance(kind, DiagramBuilder):
                kind.save(os.path.join(folder, f"{kind.name}.yaml"))
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(self.to_yaml())
        return path

    def _noted(self, text: str, section: str, key: str | None) -> str:
        note = self.notes.get((section, key))
        return f"{text}   # {note}" if note else text

    def _yaml_data(self, key: str):
        value = _yaml_plain(self.doc[key])
        if key == "blocks" and isinstance(value, dict):
            for spec in value.values():
                kind = spec.get("type") if isinstance(spec, dict) else None
                if isinstance(kind, DiagramBuilder):
                    spec["type"] = f"{kind.name}.yaml"
                elif isinstance(kind, type):
                    spec["type"] = kind.__name__
        return value


def _yaml_plain(value):
    """Plain dicts, lists and str (a LineDict, LineList or FileText is not plain YAML)."""
    if isinstance(value, dict):
        return {k: _yaml_plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_yaml_plain(v) for v in value]
    if isinstance(value, str):
        return str(value)
    return value


class _Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper that quotes a string the loader would read as a float (1e-3)."""


_Dumper.add_implicit_resolver("tag:yaml.org,2002:float", FLOAT_EXPONENT, list("-+0123456789"))


def _flow(value) -> str:
    """``value`` as one line of flow-style YAML."""
    text = yaml.dump([value], Dumper=_Dumper, default_flow_style=True, width=2**31,
                     sort_keys=False, allow_unicode=True)
    return text.strip()[1:-1]
