"""Signal routing: Mux (three scalars into a 3-vector) and Demux (a 3-vector into scalars)."""

from __future__ import annotations

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Out, Rate


class Mux(Block):
    """Stack three scalars into a vector.  y = [a, b, c]

    Example
    -------
    ``rates: {type: Mux, params: {}}``
    """

    inputs = (In("a", shape=()), In("b", shape=()), In("c", shape=()))
    outputs = (Out("y", shape=(3,), unit="like:a", depends_on=("a", "b", "c")),)
    params = ()
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        # floats -> (3,); (B,) arrays (the batch) -> (3, B): the batch stays last
        return (ops.vector(u.a, u.b, u.c),)


class Demux(Block):
    """Split a 3-vector into scalars.  x = u[0],  y = u[1],  z = u[2]

    Example
    -------
    ``axes: {type: Demux, params: {}}``
    """

    inputs = (In("u", shape=(3,)),)
    outputs = (
        Out("x", shape=(), unit="like:u", depends_on=("u",)),
        Out("y", shape=(), unit="like:u", depends_on=("u",)),
        Out("z", shape=(), unit="like:u", depends_on=("u",)),
    )
    params = ()
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        return (u.u[0], u.u[1], u.u[2])


BLOCKS = (Mux, Demux)
"""The routing blocks, for the registry."""
