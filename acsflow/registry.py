"""Every block type the CLI and the Python API know, and block modules of one's own.

``REGISTRY`` is the library (``acsflow.blocks.registry``) with the FDI blocks added
(``acsflow.fdi.registry``). ``with_blocks(modules)`` adds the ``BLOCKS`` of modules of
one's own (``.py`` files or dotted module names; runtime/blockmodules.py).
"""

from __future__ import annotations

from acsflow.blocks._core import Block
from acsflow.fdi.registry import REGISTRY
from acsflow.runtime.blockmodules import BlockModuleError, add_blocks

__all__ = ["REGISTRY", "BlockModuleError", "with_blocks"]


def with_blocks(modules=(), base: str | None = None) -> dict[str, type[Block]]:
    """A copy of ``REGISTRY`` with the blocks of ``modules`` (paths relative to ``base``,
    default the working directory); raises BlockModuleError naming the module."""
    out = dict(REGISTRY)
    for spec in modules:
        add_blocks(out, spec, base)
    return out
