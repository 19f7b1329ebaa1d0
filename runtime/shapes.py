"""Port shapes and units from declarations: fixed, ``like:<input>`` or ``param:<name>``."""

from __future__ import annotations

from typing import Any

import numpy as np

from acsflow.blocks._core import Block


def declared_shape(spec, values: dict[str, Any], input_shapes: dict[str, tuple]) -> tuple | None:
    """The shape a port declaration gives, or None while an inherited shape is unknown."""
    if isinstance(spec, tuple):
        return spec
    kind, _, ref = spec.partition(":")
    if kind == "like":
        return input_shapes.get(ref)
    if kind == "param":
        return tuple(np.shape(values[ref]))
    raise ValueError(f"bad shape declaration {spec!r}")


def declared_unit(spec: str | None, input_units: dict[str, str | None]) -> str | None:
    """The unit a port declaration gives; ``like:<input>`` passes that input's unit."""
    if spec is not None and spec.startswith("like:"):
        return input_units.get(spec[5:])
    return spec


def output_shapes(block: type[Block], values, input_shapes) -> dict[str, tuple | None]:
    """Output port shapes given the (possibly partly known) input shapes."""
    return {o.name: declared_shape(o.shape, values, input_shapes) for o in block.outputs}


def fixed_input_shapes(block: type[Block], values) -> dict[str, tuple]:
    """Input shapes that do not depend on what drives them (``like:`` ones are omitted)."""
    shapes = {}
    for i in block.inputs:
        if not (isinstance(i.shape, str) and i.shape.startswith("like:")):
            shapes[i.name] = declared_shape(i.shape, values, {})
    return shapes
