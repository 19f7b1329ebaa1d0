"""Safe YAML loading that remembers the line of every key and list item.

libyaml's C parser (PyYAML's CSafeLoader) gives the events with their marks; the data is
built straight from them (no node tree), only plain types (a SafeLoader's scalar
constructors: tags such as ``!!python/object`` are refused).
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
    """libyaml's parser (events with marks) and PyYAML's resolver; :func:`_parse` builds."""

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


_RESOLVED: dict[str, str] = {}


FLOAT_EXPONENT = re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")
"""YAML 1.1 (PyYAML) reads 1e-3 and 5e2 as strings: an exponent without a dot is a float here
(and a string of that form is quoted when written: runtime/builder.py)."""
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", FLOAT_EXPONENT, list("-+0123456789"))
_SCALARS = {f"tag:yaml.org,2002:{t}":
            getattr(yaml.constructor.SafeConstructor, f"construct_yaml_{t}")
            for t in ("null", "bool", "int", "float", "timestamp")}
"""Plain scalar types (besides str) a diagram may hold; any other tag is refused."""
_STR, _MAP, _SEQ = (f"tag:yaml.org,2002:{t}" for t in ("str", "map", "seq"))


def _error(problem: str, mark) -> yaml.MarkedYAMLError:
    return yaml.MarkedYAMLError(problem=problem, problem_mark=mark)


def _scalar(loader, event, cache: dict):
    """The value of a scalar event: str, or a plain type by PyYAML's rules; other tags and
    out-of-range values (2001-13-45, a 5000-digit int) are refused at their line."""
    tag = event.tag
    if tag is None or tag == "!":
        tag = loader.resolve(yaml.ScalarNode, event.value, event.implicit)
    if tag == _STR:
        return event.value
    if tag not in _SCALARS:
        raise _error(f"YAML tag {tag!r} is not allowed in a diagram file", event.start_mark)
    key = (tag, event.value)
    if key not in cache:
        try:
            cache[key] = _SCALARS[tag](loader, yaml.ScalarNode(tag, event.value))
        except (ValueError, OverflowError, AttributeError, TypeError, KeyError) as exc:
            # PyYAML's constructors raise AttributeError/TypeError/KeyError on an explicit
            # tag whose text does not match it (``!!timestamp abc``, ``!!bool yes schema``)
            text = event.value if len(event.value) <= 40 else event.value[:37] + "..."
            why = str(exc).split(":")[0] if isinstance(exc, (ValueError, OverflowError)) \
                else f"not a {tag.rsplit(':', 1)[-1]}"
            raise _error(f"cannot read the value {text!r} ({why})", event.start_mark) from None
    return cache[key]


def _parse(text: str):
    """LineDict/LineList/scalars built straight from libyaml's events (no node tree: 10x
    faster than composing). Refused, at their line: an alias, a tag other than the plain
    types, a key that is not a plain name, a duplicate key, nesting deeper than MAX_DEPTH,
    a second document."""
    loader = _Loader(text)
    cache: dict = {}
    stack: list[list] = []  # frames: [container, start mark, pending key, its mark]
    root, done = None, False
    try:
        while loader.check_event():
            ev = loader.get_event()
            kind = type(ev)
            if kind is yaml.ScalarEvent:
                value, mark = _scalar(loader, ev, cache), ev.start_mark
            elif kind is yaml.MappingStartEvent or kind is yaml.SequenceStartEvent:
                want = _MAP if kind is yaml.MappingStartEvent else _SEQ
                if ev.tag not in (None, "!", want):
                    raise _error(f"YAML tag {ev.tag!r} is not allowed in a diagram file",
                                 ev.start_mark)
                if len(stack) >= MAX_DEPTH:
                    raise _error(f"YAML nested deeper than {MAX_DEPTH} levels", ev.start_mark)
                box = LineDict() if want == _MAP else LineList()
                box.lines = {} if want == _MAP else []
                box.line = ev.start_mark.line + 1
                stack.append([box, ev.start_mark, _NO_KEY, None])
                continue
            elif kind is yaml.MappingEndEvent or kind is yaml.SequenceEndEvent:
                value, mark, _, _ = stack.pop()
            elif kind is yaml.AliasEvent:
                raise _error("YAML aliases (*name) are not supported in diagram files",
                             ev.start_mark)
            elif kind is yaml.DocumentStartEvent and done:
                raise _error("expected a single document in the stream, but found another "
                             "document", ev.start_mark)
            else:  # stream and document start/end
                done = done or kind is yaml.DocumentEndEvent
                continue
            if not stack:
                root = value
                continue
            frame = stack[-1]
            box = frame[0]
            if isinstance(box, LineList):
                box.append(value)
                box.lines.append(mark.line + 1)
            elif frame[2] is _NO_KEY:
                if not isinstance(value, str | int | float | bool) or value is None:
                    raise _error(f"keys must be plain names, got {value!r}", mark)
                if value in box:
                    raise _error(f"duplicate key {value!r}", mark)
                frame[2], frame[3] = value, mark
            else:
                box[frame[2]] = value
                box.lines[frame[2]] = frame[3].line + 1
                frame[2] = _NO_KEY
        return root
    finally:
        loader.dispose()


_NO_KEY = object()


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
