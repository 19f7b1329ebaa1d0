"""Shared by the reliability tests, the fuzz test and benchmarks/reliability_cases.py: a
block module of one's own with a chosen output kernel, and writers that fail as on a full
disk."""

from __future__ import annotations

import errno
import textwrap

from acsflow.runtime.builder import DiagramBuilder

OWN = '''
from acsflow.blocks import Block, In, Out, Param, Rate


class {name}(Block):
    """A block of one's own."""
    inputs = (In("u"),)
    outputs = ({outputs},)
    params = (Param("k", 2.0),)
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
{body}


BLOCKS = ({name},)
'''
"""The ``def output`` is line 13 of the module; its body starts at line 14."""


def own_module(name: str, body: str, outputs: str = 'Out("y")') -> str:
    """The text of a module whose block ``name`` has output kernel ``body``."""
    return OWN.format(name=name, body=textwrap.indent(textwrap.dedent(body), " " * 8),
                      outputs=outputs)


def own_diagram(module: str, block: str) -> str:
    """A diagram importing ``module`` and wiring a constant 1 into its ``block`` (5 s)."""
    b = DiagramBuilder("own")
    b.imports(module)
    b.add("src", "Constant", params={"value": 1.0})
    b.add("mine", block)
    b.connect("src.y", "mine.u")
    b.simulation(dt=0.005, duration=5.0)
    b.log("mine.y", every=0.5)
    return b.to_yaml()


def enospc(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


class FullFile:
    """``open(path, mode)`` on a full disk: the file is created, every write fails."""

    def __init__(self, path, mode):
        self.fh = open(path, mode)  # noqa: SIM115 - closed by close()

    def seek(self, n):
        pass

    truncate = write = flush = staticmethod(enospc)

    def fileno(self):
        return self.fh.fileno()

    def close(self):
        self.fh.close()
