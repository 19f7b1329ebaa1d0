"""Stateless math blocks: Gain, Sum, Product, Saturation."""

from __future__ import annotations

import numpy as np

from acsflow.blocks._core import Block, In, Out, Param, Rate


class Gain(Block):
    """Multiply the input by a constant.  y = k·u

    Ports
    -----
    u : in, float64, any shape, any unit
    y : out, float64, shape of u

    State
    -----
    None.

    Parameters
    ----------
    k : float, default 1.0, unit 1 (y's unit is u's unit times k's; units are not checked
        through a gain other than 1, so give ``unit`` when it matters)

    Rate
    ----
    Inherited.

    Feedthrough
    -----------
    y depends on u.

    Example
    -------
    ``gain: {type: Gain, params: {k: 2.0}}``
    """

    inputs = (In("u", shape="like:u"),)
    outputs = (Out("y", shape="like:u", depends_on=("u",)),)
    params = (Param("k", 1.0, unit="1", doc="gain"),)
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        k = p.k.reshape(p.k.shape + (1,) * (u.u.ndim - 1))
        return (k * u.u,)
