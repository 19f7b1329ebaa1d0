"""Stateless math blocks: Gain, Sum, Product, Saturation."""

from __future__ import annotations

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Like, Out, Param, Rate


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
    k : float, default 1.0, unit free: y's unit is u's unit times k's, and k carries the
        unit it is given (``k: "2.0 V/rad"`` turns rad into V; a plain number is unitless)

    Rate
    ----
    Inherited.

    Feedthrough
    -----------
    y depends on u.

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

    Ports
    -----
    a : in, float64, any shape, any unit
    b : in, float64, shape of a, a's unit (checked: rad + rad/s is an error)
    y : out, float64, shape of a, unit of a

    State
    -----
    None.

    Parameters
    ----------
    sign_a : float, default 1.0, unit 1 (weight of a; +1 or -1 for a plain sum/difference)
    sign_b : float, default 1.0, unit 1 (weight of b; -1.0 makes y = a - b)

    Rate
    ----
    Inherited.

    Feedthrough
    -----------
    y depends on a and b.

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

    Ports
    -----
    a : in, float64, any shape, any unit
    b : in, float64, shape of a, any unit
    y : out, float64, shape of a, a's unit times b's

    State
    -----
    None.

    Parameters
    ----------
    None.

    Rate
    ----
    Inherited.

    Feedthrough
    -----------
    y depends on a and b.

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

    Ports
    -----
    u : in, float64, any shape, any unit
    y : out, float64, shape of u, unit of u

    State
    -----
    None.

    Parameters
    ----------
    lower : float, default -1.0, unit of u (lower limit; a quantity, ``"-5 V"``, is checked
        against u's unit and converted into it)
    upper : float, default 1.0, unit of u (upper limit; lower <= upper is checked when the
        parameters are resolved)

    Rate
    ----
    Inherited.

    Feedthrough
    -----------
    y depends on u.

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
