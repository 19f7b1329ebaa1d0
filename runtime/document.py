"""The diagram document: what a diagram file parses into and a DiagramBuilder records.

One type, :class:`DiagramDocument`: ``doc`` (the file's keys as yamlfile's LineDict and
LineList, every entry at its line), ``file`` (what errors name) and ``folder`` (where its
relative paths start). A file is read into one with :meth:`DiagramDocument.read`; a
builder (runtime/builder.py) is one, its entries at the Python lines of its calls. The
loader (runtime/loader.py) flattens documents only, so a file and a builder meet one set
of checks and one ``file:line``. The names both sides share live here too: the schema
version, the top-level keys, :class:`PortRef`, :class:`FileText`, :func:`folder_of`, and
what a document itself must be (:meth:`DiagramDocument.problems`: a mapping of the known
keys at this schema), before anything is flattened.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from acsflow.runtime.errors import Where
from acsflow.runtime.params import suggest
from acsflow.runtime.yamlfile import LineDict, line_of, load_yaml

SCHEMA = 1
TOP_KEYS = (
    "schema", "diagram", "description", "imports", "parameters", "inports", "outports",
    "blocks", "connections", "simulation", "log",
)


@dataclass(frozen=True)
class PortRef:
    """A port of a leaf block: ``path`` like ``wheel/motor`` and the port name."""

    path: str
    port: str

    def __str__(self) -> str:
        return f"{self.path}.{self.port}"


class FileText(str):
    """A string parameter value that remembers the folder of the diagram file writing it,
    so a file-valued parameter resolves relative to that file (FileParam)."""

    base: str

    def __new__(cls, text: str, base: str):
        out = super().__new__(cls, text)
        out.base = base
        return out

    def __getnewargs__(self):
        return (str(self), self.base)


def folder_of(file: str) -> str:
    """Where relative paths written in ``file`` start: its folder (a builder's ``folder``)."""
    return getattr(file, "base", None) or os.path.dirname(os.path.abspath(file))


class DiagramDocument:
    """A diagram's keys (``doc``), the ``file`` its errors name and the ``folder`` its
    relative paths start from."""

    def __init__(self, file: str, folder: str, doc: LineDict):
        self.file, self.folder, self.doc = file, folder, doc

    @classmethod
    def read(cls, path: str) -> DiagramDocument:
        """The document of the diagram file ``path``, at its own lines (a file that cannot
        be parsed raises yamlfile's one-line DiagramError)."""
        return cls(path, os.path.dirname(os.path.abspath(path)), load_yaml(path))

    def problems(self, file: str | None = None) -> list[tuple[Where, str]]:
        """What is wrong with the document itself, each at ``file`` (default its own) and
        line: not a mapping, an unknown top-level key, another schema."""
        file = self.file if file is None else file
        data = self.doc
        if not isinstance(data, dict):
            return [(Where(file, 1, ""), "a diagram file must be a mapping of keys")]
        out = [(Where(file, line_of(data, key), str(key)),
                f"unknown key{suggest(str(key), TOP_KEYS)}") for key in data if key not in TOP_KEYS]
        if data.get("schema") != SCHEMA:
            out.append((Where(file, line_of(data, "schema"), "schema"),
                        f"schema must be {SCHEMA}, got {data.get('schema')!r}"))
        return out
