"""Attitude controller and sensors: PID (eq 2.36), ideal sensor (eq 2.7), lagged sensor (eq 2.6)."""

from __future__ import annotations

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Like, Out, Param, Rate, StateVar


class PID(Block):
    """Thesis PID, derivative on measurement.  u = u_trim + K_d·((z1 + z2)·e + z1·z2·∫e dt − Ω)

    With e the attitude error (setpoint − angle on one axis; the body's error rotation vector
    on three) and Ω the measured body rate. This is the thesis's
    C(s) = K_d·(s + z_c1)·(s + z_c2)/s (eq 2.36), i.e. K_p = K_d·(z1 + z2), K_i = K_d·z1·z2 and
    derivative gain K_d, with the derivative acting on the measurement (−Ω = de/dt for a
    constant setpoint) instead of on the error. Eq 2.38's derivative-on-error form is the
    linear design model only: its response relies on a derivative kick that the wheel's
    ±5 V clip removes (reaction_wheel.md 1.7). K_d is negative because of F_w's minus sign
    (eq 2.13). ``trim`` is the friction trim u_trim, the command that holds the wheel at its
    initial speed (the wheel's ``trim`` output, FrictionTrim): the loop starts there, the
    integral starting at 0 (started from a zero command instead, it meets a large friction
    transient, ~19 % overshoot and > 120 s settling). Anti-windup by conditional
    integration: the integral is frozen while |u| > u_limit and e would drive u further out
    (u·K_d·z1·z2·e > 0). The output is not clipped here; MotorTorqueControl clips it.

    Defaults (z1 = 0.15 1/s, z2 = 0.002 1/s, K_d = −1000·I/22 V·s/rad for I = 22 kg·m²,
    reaction_wheel.md 1.7: ~4 % overshoot, 16-21 s settling, e_ss < 0.13°) are what
    ``acsflow design-pid`` computes; scale K_d with the axis inertia.

    Example
    -------
    ``pid: {type: PID, params: {kd: -1000.0, z1: 0.15, z2: 0.002}}``
    """

    inputs = (
        In("error", (), "rad", doc="attitude error"),
        In("rate", (), "rad/s", doc="measured body rate"),
        In("trim", (), "V", doc="friction trim"),
    )
    outputs = (
        Out("command", (), "V", depends_on=("error", "rate", "trim"), doc="command voltage"),
    )
    params = (
        Param("kd", -1000.0, unit="V*s/rad", doc="derivative gain K_d"),
        Param("z1", 0.15, unit="1/s", doc="controller zero z_c1"),
        Param("z2", 0.002, unit="1/s", doc="controller zero z_c2"),
        Param("u_limit", 5.0, unit="V", low=0.0, low_open=True, doc="anti-windup level"),
    )
    states = (StateVar("integral", "rad*s", 0.0, doc="∫e dt"),)
    rate = Rate.continuous()

    @staticmethod
    def output(t, x, u, p):
        cmd = u.trim + p.kd * ((p.z1 + p.z2) * u.error + p.z1 * p.z2 * x[0] - u.rate)
        return (cmd,)

    @staticmethod
    def derivative(t, x, u, p):
        e = u.error
        cmd = u.trim + p.kd * ((p.z1 + p.z2) * e + p.z1 * p.z2 * x[0] - u.rate)
        winding = (np.abs(cmd) > p.u_limit) & (cmd * (p.kd * p.z1 * p.z2 * e) > 0.0)
        return (ops.where(winding, 0.0, e),)


class Sensor(Block):
    """Ideal attitude sensor.  y = K_s·u  (eq 2.7; the thesis uses K_s = 1)

    Example
    -------
    ``sensor: {type: Sensor, params: {ks: 1.0}}``
    """

    inputs = (In("u", shape=Like("u"), doc="true value"),)
    outputs = (Out("y", shape=Like("u"), unit="like:u", depends_on=("u",), doc="measurement"),)
    params = (Param("ks", 1.0, unit="1", doc="sensor gain K_s"),)
    rate = Rate.inherited()
    pointwise = True

    @staticmethod
    def output(t, x, u, p):
        return (p.ks * u.u,)


class LaggedSensor(Block):
    """First-order lag sensor.  T_s·dy/dt = K_s·u - y,  F_s = K_s/(1 + T_s·s)  (eq 2.6)

    Scalar only (one axis per block).

    Example
    -------
    ``sensor: {type: LaggedSensor, params: {tau_s: 0.1}}``
    """

    inputs = (In("u", (), doc="true value"),)
    outputs = (Out("y", (), unit="like:u", depends_on=(), doc="measurement"),)
    params = (
        Param("ks", 1.0, unit="1", doc="sensor gain K_s"),
        Param("tau_s", 0.1, unit="s", low=0.0, low_open=True, doc="time constant T_s"),
        Param("y0", 0.0, unit="like:u", doc="initial output (unit of u)"),
    )
    states = (StateVar("y", "1", "y0", doc="the sensor output, in u's unit"),)
    rate = Rate.continuous()

    @staticmethod
    def output(t, x, u, p):
        return (x[0],)

    @staticmethod
    def derivative(t, x, u, p):
        return ((p.ks * u.u - x[0]) / p.tau_s,)


BLOCKS = (PID, Sensor, LaggedSensor)
