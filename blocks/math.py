"""Stateless math blocks: Gain, Sum, Product, Saturation."""

from __future__ import annotations

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Like, Out, Param, Rate


class Gain(Block):
    """Multiply the input by a constant.  y = k·u

    Example
    -------
    ``gain: {type: Gain, params: {k: 2.0}}``, ``kp: {type: Gain, params: {k: "-60 V/rad"}}``
    """

    inputs = (In("u", shape=Like("u")),)
    outputs = (Out("y", shape=Like("u"), unit="of:u*k", depends_on=("u",)),)
    params = (Param("k", 1.0, unit="1", doc="gain; may carry a unit: \"2 V/rad\""),)
    rate = Rate.inherited()
    pointwise = True

    @staticmethod
    def output(t, x, u, p):
        return (u.u * p.k,)


class Sum(Block):
    """Signed sum of two inputs.  y = sign_a·a + sign_b·b

    Example
    -------
    ``error: {type: Sum, params: {sign_a: 1.0, sign_b: -1.0}}``
    """

    inputs = (In("a", shape=Like("a")), In("b", shape=Like("a"), unit="like:a"))
    outputs = (Out("y", shape=Like("a"), unit="like:a", depends_on=("a", "b")),)
    params = (
        Param("sign_a", 1.0, unit="1", doc="weight of a"),
        Param("sign_b", 1.0, unit="1", doc="weight of b"),
    )
    rate = Rate.inherited()
    pointwise = True

    @staticmethod
    def output(t, x, u, p):
        return (u.a * p.sign_a + u.b * p.sign_b,)


class Product(Block):
    """Element-wise product of two inputs.  y = a·b

    Example
    -------
    ``power: {type: Product, params: {}}``
    """

    inputs = (In("a", shape=Like("a")), In("b", shape=Like("a")))
    outputs = (Out("y", shape=Like("a"), unit="of:a*b", depends_on=("a", "b")),)
    params = ()
    rate = Rate.inherited()
    pointwise = True

    @staticmethod
    def output(t, x, u, p):
        return (u.a * u.b,)


class Saturation(Block):
    """Clip the input to [lower, upper].  y = min(max(u, lower), upper)

    Example
    -------
    ``torque_limit: {type: Saturation, params: {lower: -0.2, upper: 0.2}}``
    """

    inputs = (In("u", shape=Like("u")),)
    outputs = (Out("y", shape=Like("u"), unit="like:u", depends_on=("u",)),)
    params = (
        Param("lower", -1.0, unit="like:u", doc="lower limit, in u's unit"),
        Param("upper", 1.0, unit="like:u", doc="upper limit, in u's unit"),
    )
    rate = Rate.inherited()
    pointwise = True

    @classmethod
    def check_values(cls, values):
        lower, upper = float(values["lower"]), float(values["upper"])
        if lower > upper:
            return f"lower must be <= upper, got lower={lower:g} > upper={upper:g}"
        return None

    @staticmethod
    def output(t, x, u, p):
        return (ops.clip(u.u, p.lower, p.upper),)


BLOCKS = (Gain, Sum, Product, Saturation)
"""The math blocks, for the registry."""
