"""Port shapes from declarations (units: runtime/units.py).

A shape spec is a tuple of ints, ``like:<input>`` (another input's shape), ``param:<name>``
(the shape of a parameter's value), or ``rows:<name>`` / ``cols:<name>``: a vector as long as
a matrix parameter has rows / columns, i.e. ``(shape[0],)`` / ``(shape[1],)``. A parameter
given with fewer than two dimensions is one row (for ``rows:``) or one column (for
``cols:``), so the port is a scalar ``()``: this is how StateSpace takes a flat ``B``
(n,) as a single scalar input and a flat ``C`` (n,) as a single scalar output.
"""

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
    if kind in ("rows", "cols"):
        dims = np.shape(values[ref])
        return (dims[0 if kind == "rows" else 1],) if len(dims) >= 2 else ()
    raise ValueError(f"bad shape declaration {spec!r}")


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
