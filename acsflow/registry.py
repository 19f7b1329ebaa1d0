"""Every block type the CLI and the Python API know, and block modules of one's own.

``REGISTRY`` is the library (``acsflow.blocks.registry``) with the FDI blocks added
(``acsflow.fdi.registry``); ``HOOKS``: what FDI adds around a run (runtime/simulator.py
RunHooks). ``with_blocks(modules)`` adds the ``BLOCKS`` of modules of
one's own (``.py`` files or dotted module names; runtime/blockmodules.py).
"""

from __future__ import annotations

from acsflow.blocks._core import Block
from acsflow.fdi.registry import HOOKS, REGISTRY
from acsflow.runtime.blockmodules import BlockModuleError, add_blocks

__all__ = ["HOOKS", "NAME", "REGISTRY", "BlockModuleError", "with_blocks"]

NAME = "acsflow.registry:REGISTRY"
"""``REGISTRY`` by name: what executor workers import (runtime/simulator.py Source)."""


def with_blocks(modules=(), base: str | None = None) -> dict[str, type[Block]]:
    """A copy of ``REGISTRY`` with the blocks of ``modules`` (paths relative to ``base``,
    default the working directory); raises BlockModuleError naming the module."""
    out = dict(REGISTRY)
    for spec in modules:
        add_blocks(out, spec, base)
    return out
