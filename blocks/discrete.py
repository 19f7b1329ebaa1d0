"""Discrete-time blocks: ZeroOrderHold, UnitDelay, DiscreteDerivative.

At every sample hit (t = k·period_s) the runtime calls ``output(t, x, u, p)`` and then
``update(t, x, u, p, w)`` for the next state; between hits the outputs are held.
"""

from __future__ import annotations

from acsflow.blocks._core import Block, In, Like, Out, Param, Rate, ShapeOf, StateVar

_PERIOD = Param("period_s", unit="s", low=0.0, low_open=True, doc="sample period")


class ZeroOrderHold(Block):
    """Sample u every period_s and hold it.  y(t) = u(t_k) for t_k <= t < t_k + period_s

    y depends on u (y = u at each sample hit, as Simulink's Zero-Order Hold); use
    UnitDelay for a one-sample delay, which breaks algebraic loops. The runtime holds the
    output between hits (no state).

    Example
    -------
    ``adc: {type: ZeroOrderHold, params: {period_s: 0.1}}``
    """

    inputs = (In("u", shape=Like("u")),)
    outputs = (Out("y", shape=Like("u"), unit="like:u", depends_on=("u",)),)
    params = (_PERIOD,)
    rate = Rate.discrete("period_s")

    @staticmethod
    def output(t, x, u, p):
        return (u.u,)

    @staticmethod
    def update(t, x, u, p, w):
        return x  # no state


class UnitDelay(Block):
    """Delay u by one sample.  y[k] = x[k],  x[k+1] = u[k]  (so y[k] = u[k−1], y[0] = x0)

    Example
    -------
    ``delay: {type: UnitDelay, params: {period_s: 0.1, x0: 0.0}}``
    """

    inputs = (In("u", shape=ShapeOf("x0")),)
    outputs = (Out("y", shape=ShapeOf("x0"), unit="like:u", depends_on=()),)
    params = (_PERIOD, Param("x0", 0.0, unit="like:u", kind="array", doc="initial output"))
    states = (StateVar("x", initial="x0", shape=ShapeOf("x0"), doc="the previous sample of u"),)
    rate = Rate.discrete("period_s")

    @staticmethod
    def output(t, x, u, p):
        return (x,)

    @staticmethod
    def update(t, x, u, p, w):
        return u.u


class DiscreteDerivative(Block):
    """Backward-difference derivative.  y[k] = (u[k] − u[k−1]) / period_s,  x[k+1] = u[k]

    Example
    -------
    ``rate_est: {type: DiscreteDerivative, params: {period_s: 0.01, u0: 0.0}}``
    """

    inputs = (In("u", shape=ShapeOf("u0")),)
    outputs = (Out("y", shape=ShapeOf("u0"), unit="of:u/s", depends_on=("u",)),)
    params = (_PERIOD, Param("u0", 0.0, unit="like:u", kind="array",
                             doc="previous input at start"))
    states = (StateVar("x", initial="u0", shape=ShapeOf("u0"), doc="the previous sample of u"),)
    rate = Rate.discrete("period_s")

    @staticmethod
    def output(t, x, u, p):
        return ((u.u - x) / p.period_s,)

    @staticmethod
    def update(t, x, u, p, w):
        return u.u


BLOCKS = (ZeroOrderHold, UnitDelay, DiscreteDerivative)
"""The discrete blocks, for the registry."""
