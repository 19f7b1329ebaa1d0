"""Safe YAML loading that remembers the line of every key and list item.

Only plain data is built (PyYAML's SafeLoader: tags such as ``!!python/object`` are refused).
Aliases are refused too, so a file cannot expand into an exponential structure, and
duplicate keys are an error rather than a silent overwrite.
"""

from __future__ import annotations

import re

import yaml

from acsflow.runtime.errors import DiagramError, Where

MAX_BYTES = 2_000_000


class LineDict(dict):
    """A dict from YAML; ``lines[key]`` is the 1-based line of each key."""

    lines: dict


class LineList(list):
    """A list from YAML; ``lines[i]`` is the 1-based line of item i."""

    lines: list


class _Loader(yaml.SafeLoader):
    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.MarkedYAMLError(
                problem="YAML aliases (*name) are not supported in diagram files",
                problem_mark=event.start_mark,
            )
        return super().compose_node(parent, index)

    def construct_object(self, node, deep=False):
        # Scalars that match a YAML type but are out of range (2001-13-45, a 5000-digit int)
        # raise ValueError/OverflowError inside PyYAML: report them at their line.
        try:
            return super().construct_object(node, deep=deep)
        except (ValueError, OverflowError) as exc:
            text = str(node.value) if isinstance(node, yaml.ScalarNode) else node.tag
            text = text if len(text) <= 40 else text[:37] + "..."
            reason = str(exc).split(":")[0]
            raise yaml.MarkedYAMLError(problem=f"cannot read the value {text!r} ({reason})",
                                       problem_mark=node.start_mark) from None

    def construct_mapping(self, node, deep=False):
        out = LineDict()
        out.lines = {}
        for key_node, value_node in node.value:
            key = self.construct_object(key_node, deep=True)
            if not isinstance(key, str | int | float | bool) or key is None:
                raise yaml.MarkedYAMLError(
                    problem=f"keys must be plain names, got {key!r}",
                    problem_mark=key_node.start_mark,
                )
            if key in out:
                raise yaml.MarkedYAMLError(
                    problem=f"duplicate key {key!r}", problem_mark=key_node.start_mark
                )
            out[key] = self.construct_object(value_node, deep=True)
            out.lines[key] = key_node.start_mark.line + 1
        return out

    def construct_sequence(self, node, deep=False):
        out = LineList(self.construct_object(child, deep=True) for child in node.value)
        out.lines = [child.start_mark.line + 1 for child in node.value]
        return out


_Loader.add_constructor("tag:yaml.org,2002:map", _Loader.construct_mapping)
_Loader.add_constructor("tag:yaml.org,2002:seq", _Loader.construct_sequence)
# YAML 1.1 (PyYAML) reads 1e-3 and 5e2 as strings: an exponent without a dot is a float here.
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def load_value(text: str):
    """One value given on the command line (``--set k=1e-3``), read like a diagram value."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader


def load_yaml(path: str):
    """Parse ``path`` into LineDict/LineList data or raise a one-line DiagramError."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise DiagramError([(Where(path, None, ""), f"cannot read file: {exc.strerror}")]) from None
    if len(raw) > MAX_BYTES:
        raise DiagramError([(Where(path, None, ""), f"file larger than {MAX_BYTES} bytes")])
    try:
        text = raw.decode("utf-8")
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader
    except UnicodeDecodeError:
        raise DiagramError([(Where(path, None, ""), "file is not UTF-8 text")]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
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
        raise DiagramError([(Where(path, None, ""), "YAML nested too deeply")]) from None
    except yaml.YAMLError as exc:
        problem = " ".join(str(exc).split()) or "unreadable YAML"
        raise DiagramError([(Where(path, None, ""), f"invalid YAML: {problem}")]) from None


def line_of(container, key) -> int | None:
    """The line of ``key`` (or list index) in a LineDict/LineList, when known."""
    lines = getattr(container, "lines", None)
    if lines is None:
        return None
    if isinstance(lines, dict):
        return lines.get(key)
    return lines[key] if isinstance(key, int) and 0 <= key < len(lines) else None
