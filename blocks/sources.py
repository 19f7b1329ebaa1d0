"""Source blocks (no inputs): Constant, Step, Clock."""

from __future__ import annotations

from acsflow.blocks import ops
from acsflow.blocks._core import Block, Out, Param, Rate, ShapeOf


class Constant(Block):
    """A constant signal.  y = value

    Example
    -------
    ``bias: {type: Constant, params: {value: [0.0, 0.0, 1.0]}}``
    """

    outputs = (Out("y", shape=ShapeOf("value"), unit="given:value", depends_on=()),)
    params = (Param("value", 1.0, unit="1", kind="array", doc="the constant output"),)
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        return (p.value + 0.0,)  # a new value: y never aliases the parameter


class Step(Block):
    """A step at step_time_s.  y = final if t >= step_time_s else initial

    Example
    -------
    ``cmd: {type: Step, params: {step_time_s: 2.0, initial: 0.0, final: 0.5}}``
    """

    outputs = (Out("y", shape=(), depends_on=()),)
    params = (
        Param("step_time_s", 1.0, unit="s", doc="time of the step"),
        Param("initial", 0.0, unit="1", doc="value before the step"),
        Param("final", 1.0, unit="1", doc="value at and after the step"),
    )
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        return (ops.where(t >= p.step_time_s, p.final, p.initial),)


class Clock(Block):
    """The simulation time.  y = t

    Example
    -------
    ``clock: {type: Clock, params: {}}``
    """

    outputs = (Out("y", shape=(), unit="s", depends_on=()),)
    params = ()
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        return (t,)  # the same for every scenario; the runtime broadcasts it


BLOCKS = (Constant, Step, Clock)
"""The source blocks, for the registry."""
