"""Safe YAML loading that remembers the line of every key and list item.

libyaml's C parser (PyYAML's CSafeLoader, 50-100x faster than the pure-Python one) composes
the nodes, which keep their marks; only plain data is built (a SafeLoader's constructors:
tags such as ``!!python/object`` are refused).
Aliases are refused too, so a file cannot expand into an exponential structure, and
duplicate keys are an error rather than a silent overwrite.
"""

from __future__ import annotations

import re

import yaml

from acsflow.runtime.errors import DiagramError, Where

MAX_BYTES = 2_000_000


class LineDict(dict):
    """A dict from YAML; ``lines[key]`` is the 1-based line of each key, ``line`` its own."""

    lines: dict
    line: int


class LineList(list):
    """A list from YAML; ``lines[i]`` is the 1-based line of item i, ``line`` its own."""

    lines: list
    line: int


MAX_DEPTH = 100
"""Nesting levels of lists and mappings a diagram file may have."""

_CBase = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's parser when installed


class _Loader(_CBase):
    """libyaml's parser and composer; the resolver below; data built by :func:`_build`."""

    def resolve(self, kind, value, implicit):
        # A plain scalar's tag depends only on its text: diagrams repeat keys and values.
        if kind is yaml.ScalarNode and implicit == (True, False):
            tag = _RESOLVED.get(value)
            if tag is None:
                tag = _RESOLVED[value] = super().resolve(kind, value, implicit)
                if len(_RESOLVED) > 100_000:
                    _RESOLVED.clear()
            return tag
        return super().resolve(kind, value, implicit)

    def descend_resolver(self, current_node, current_index):
        pass  # no path resolvers are registered

    def ascend_resolver(self):
        pass


_RESOLVED: dict[str, str] = {}


# YAML 1.1 (PyYAML) reads 1e-3 and 5e2 as strings: an exponent without a dot is a float here.
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)
_SCALARS = {f"tag:yaml.org,2002:{t}":
            getattr(yaml.constructor.SafeConstructor, f"construct_yaml_{t}")
            for t in ("null", "bool", "int", "float", "timestamp")}
"""Plain scalar types (besides str) a diagram may hold; any other tag is refused."""
_STR, _MAP, _SEQ = (f"tag:yaml.org,2002:{t}" for t in ("str", "map", "seq"))


def _error(problem: str, node) -> yaml.MarkedYAMLError:
    return yaml.MarkedYAMLError(problem=problem, problem_mark=node.start_mark)


class _Alias(Exception):
    """A node reached twice while building: the file has an alias."""


def _build(node, ctor, seen: set, depth: int = 1):
    """LineDict/LineList/scalars from a node tree. Refused, at their line: an alias (a node
    reached twice: libyaml shares the anchored node), a tag other than the plain types,
    a key that is not a plain name, a duplicate key, nesting deeper than MAX_DEPTH."""
    if id(node) in seen:
        raise _Alias
    seen.add(id(node))
    tag = node.tag
    if isinstance(node, yaml.ScalarNode):
        if tag == _STR:
            return node.value
        if tag not in _SCALARS:
            raise _error(f"YAML tag {tag!r} is not allowed in a diagram file", node)
        try:
            return _SCALARS[tag](ctor, node)
        except (ValueError, OverflowError) as exc:
            # Out of range for its type (2001-13-45, a 5000-digit int): report its line.
            text = str(node.value)
            text = text if len(text) <= 40 else text[:37] + "..."
            raise _error(f"cannot read the value {text!r} ({str(exc).split(':')[0]})",
                         node) from None
    if depth > MAX_DEPTH:
        raise _error(f"YAML nested deeper than {MAX_DEPTH} levels", node)
    if tag not in (_MAP, _SEQ):
        raise _error(f"YAML tag {tag!r} is not allowed in a diagram file", node)
    if isinstance(node, yaml.SequenceNode):
        out = LineList(_build(child, ctor, seen, depth + 1) for child in node.value)
        out.lines = [child.start_mark.line + 1 for child in node.value]
    else:
        out = LineDict()
        out.lines = {}
        for key_node, value_node in node.value:
            key = _build(key_node, ctor, seen, depth + 1)
            if not isinstance(key, str | int | float | bool) or key is None:
                raise _error(f"keys must be plain names, got {key!r}", key_node)
            if key in out:
                raise _error(f"duplicate key {key!r}", key_node)
            out[key] = _build(value_node, ctor, seen, depth + 1)
            out.lines[key] = key_node.start_mark.line + 1
    out.line = node.start_mark.line + 1
    return out


def _parse(text: str):
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        return None if node is None else _build(node, loader, set())
    except _Alias:
        mark = next(t.start_mark for t in yaml.scan(text, Loader=_Loader)
                    if isinstance(t, yaml.AliasToken))
        raise yaml.MarkedYAMLError(
            problem="YAML aliases (*name) are not supported in diagram files",
            problem_mark=mark) from None
    finally:
        loader.dispose()


def load_value(text: str):
    """One value given on the command line (``--set k=1e-3``), read like a diagram value."""
    return _parse(text)


def load_yaml(path: str):
    """Parse ``path`` into LineDict/LineList data or raise a one-line DiagramError."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise DiagramError([(Where(path, None, ""), f"cannot read file: {exc.strerror}")]) from None
    if len(raw) > MAX_BYTES:
        line = raw.count(b"\n", 0, MAX_BYTES) + 1
        raise DiagramError([(Where(path, line, ""), f"file larger than {MAX_BYTES} bytes")])
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise DiagramError([(Where(path, line, ""), "file is not UTF-8 text")]) from None
    try:
        data = _parse(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        # libyaml marks an error at the end of the input one line past a final newline
        line = min(mark.line + 1, text.count("\n") + 1) if mark else 1
        problem = " ".join(str(exc.problem or exc.context or "invalid YAML").split())
        raise DiagramError([(Where(path, line, ""), problem)]) from None
    except yaml.reader.ReaderError as exc:
        # Control characters (NUL, ESC, ...): no mark, but a character position.
        line = text.count("\n", 0, max(exc.position, 0)) + 1
        char = exc.character
        char = char if isinstance(char, int) else ord(str(char)[:1] or "?")
        raise DiagramError([(Where(path, line, ""),
                             f"character #x{char:04x} is not allowed in a YAML file")]) from None
    except RecursionError:
        raise DiagramError([(Where(path, 1, ""), "YAML nested too deeply")]) from None
    except yaml.YAMLError as exc:
        problem = " ".join(str(exc).split()) or "unreadable YAML"
        raise DiagramError([(Where(path, 1, ""), f"invalid YAML: {problem}")]) from None
    if isinstance(data, LineDict):
        data.end_line = text.count("\n") + (0 if text.endswith("\n") else 1)
    return data


def line_of(container, key) -> int | None:
    """The line of ``key`` (or list index) in a LineDict/LineList, or of the container
    itself when the key is absent; None for data not read from a file."""
    lines = getattr(container, "lines", None)
    if lines is None:
        return None
    if isinstance(lines, dict):
        found = lines.get(key)
    else:
        found = lines[key] if isinstance(key, int) and 0 <= key < len(lines) else None
    return found if found is not None else getattr(container, "line", None)
