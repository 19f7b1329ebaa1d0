"""Text descriptions of block types, from their declarations (``acsflow blocks``)."""

from __future__ import annotations

import inspect
import os

from acsflow.blocks._core import REQUIRED, Block, depends


def _shape(spec) -> str:
    if isinstance(spec, tuple):
        return "scalar" if spec == () else "x".join(map(str, spec))
    return str(spec)  # Like("u") -> "like u", ShapeOf("x0") -> "shape of x0"


def describe_block(name: str, block: type[Block], full: bool = False) -> str:
    """Summary line, ports, parameters with units and bounds, rate: one block; ``full``
    adds the whole docstring (with its [R] flags) and where the block is defined."""
    doc = inspect.cleandoc(block.__doc__ or "").splitlines()
    lines = [f"{name}: {doc[0] if doc else ''}"]
    rate = block.rate.kind + (f" (period {block.rate.period})" if block.rate.period else "")
    lines.append(f"  rate: {rate}")
    for i in block.inputs:
        lines.append(f"  in   {i.name:<16s} {_shape(i.shape):<12s} [{i.unit or 'any'}]")
    for o in block.outputs:
        dep = ", ".join(depends(o, block)) or "state only"
        lines.append(f"  out  {o.name:<16s} {_shape(o.shape):<12s} [{o.unit or 'any'}]"
                     f"  depends on: {dep}")
    for s in block.states:
        lines.append(f"  state {s.name:<15s} {s.describe():<12s} [{s.unit}]")
    for q in block.params:
        default = "required" if q.default is REQUIRED else repr(q.default)
        lines.append(f"  param {q.name:<15s} = {default:<14s} [{q.unit}] {' '.join(q.bounds())}"
                     + (f"  {q.doc}" if q.doc else ""))
    if full:
        try:
            where = inspect.getsourcefile(block) or ""
            if not os.path.relpath(where).startswith(".."):
                where = os.path.relpath(where)
        except (TypeError, ValueError):
            where = block.__module__
        lines.append(f"  defined in {where} ({block.__qualname__})")
        if len(doc) > 1:
            lines += ["", *doc[1:]]
    return "\n".join(lines)
