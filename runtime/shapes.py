"""Port, state and noise shapes from declarations (units: runtime/units.py).

A shape spec is a tuple of ints or one of the specs of :mod:`acsflow.blocks._core`:
``Like("u")`` (another input's shape), ``ShapeOf("x0")`` (the shape of a parameter's
value), ``RowsOf("C")`` / ``ColsOf("B")``: a vector as long as a matrix parameter has rows /
columns, i.e. ``(shape[0],)`` / ``(shape[1],)``. A parameter given with fewer than two
dimensions is one row (for ``RowsOf``) or one column (for ``ColsOf``), so the port is a
scalar ``()``: this is how StateSpace takes a flat ``B`` (n,) as a single scalar input and
a flat ``C`` (n,) as a single scalar output.

The kernels see every value in its declared shape, whatever the backend: a port, a shaped
state (:func:`state_shape`) or shaped draws (:func:`noise_shape`) of shape () as a float,
others as arrays of their shape. The interpreter (runtime/calls.py) and the generated loop
(runtime/codegen.py) shape them from these functions.
"""

from __future__ import annotations

from typing import Any

from acsflow.blocks._core import Block, Like, ShapeOf


def declared_shape(spec, values: dict[str, Any], input_shapes: dict[str, tuple]) -> tuple | None:
    """The shape a port declaration gives, or None while an inherited shape is unknown."""
    if isinstance(spec, tuple):
        return spec
    return spec.of(values, input_shapes)


def output_shapes(block: type[Block], values, input_shapes) -> dict[str, tuple | None]:
    """Output port shapes given the (possibly partly known) input shapes."""
    return {o.name: declared_shape(o.shape, values, input_shapes) for o in block.outputs}


def fixed_input_shapes(block: type[Block], values) -> dict[str, tuple]:
    """Input shapes that do not depend on what drives them (``Like`` ones are omitted)."""
    return {i.name: declared_shape(i.shape, values, {}) for i in block.inputs
            if not isinstance(i.shape, Like)}


def state_shape(block: type[Block], values: dict[str, Any]) -> tuple | None:
    """The shape kernels see the state in: a block's only StateVar declared with a
    ``shape``; None for the flat (nx,) state vector."""
    if len(block.states) != 1 or block.states[0].shape is None:
        return None
    return declared_shape(block.states[0].shape, values, {})


def noise_shape(block: type[Block], values: dict[str, Any]) -> tuple | None:
    """The shape kernels see the draws ``w`` in (``noise = ShapeOf(param)``), else None
    (the flat (n,) draws)."""
    return declared_shape(block.noise, values, {}) if isinstance(block.noise, ShapeOf) \
        else None
