"""Satellite body dynamics: one decoupled axis (eq 2.29) and three coupled axes (revised 2.27)."""

from __future__ import annotations

import numpy as np

from acsflow.blocks._core import Block, In, Out, Param, Rate, StateVar


class Vec3Param(Param):
    """An array parameter that must hold exactly three numbers (one per body axis)."""

    def check(self, value):
        problem = super().check(value)
        if problem:
            return problem
        if np.shape(value) != (3,):
            return f"must be a list of 3 numbers (x, y, z), got shape {np.shape(value)}"
        return None


class Body1Axis(Block):
    """Single-axis rigid body.  I·d²θ/dt² = τ + τ_dis  (eq 2.28-2.29, F_b = 1/(I s²))

    The decoupled body model the thesis uses for the PID design. ``torque`` is the wheel's
    reaction torque (Rotor.reaction_torque), ``disturbance`` the external torque.

    Ports
    -----
    torque : in, float64, shape (), unit N*m (wheel reaction torque)
    disturbance : in, float64, shape (), unit N*m (external disturbance torque)
    angle : out, float64, shape (), unit rad (attitude angle θ, state)
    rate : out, float64, shape (), unit rad/s (body rate dθ/dt, state)

    State
    -----
    angle : θ, unit rad, initial ``angle0``;
    rate : Ω, unit rad/s, initial ``rate0``.

    Parameters
    ----------
    inertia : float, default 22.0, unit kg*m^2, > 0 (axis moment of inertia I)
    angle0 : float, default 0.0, unit rad (initial angle)
    rate0 : float, default 0.0, unit rad/s (initial rate)

    Rate
    ----
    Continuous.

    Feedthrough
    -----------
    None: angle and rate depend on the state only.

    Example
    -------
    ``body: {type: Body1Axis, params: {inertia: 22.0}}``
    """

    inputs = (
        In("torque", (), "N*m", doc="wheel reaction torque"),
        In("disturbance", (), "N*m", doc="external disturbance torque"),
    )
    outputs = (
        Out("angle", (), "rad", depends_on=(), doc="attitude angle"),
        Out("rate", (), "rad/s", depends_on=(), doc="body rate"),
    )
    params = (
        Param("inertia", 22.0, unit="kg*m^2", low=0.0, low_open=True, doc="moment of inertia"),
        Param("angle0", 0.0, unit="rad", doc="initial angle"),
        Param("rate0", 0.0, unit="rad/s", doc="initial rate"),
    )
    states = (StateVar("angle", "rad", "angle0"), StateVar("rate", "rad/s", "rate0"))
    rate = Rate.continuous()

    @staticmethod
    def output(t, x, u, p):
        return (x[0], x[1])

    @staticmethod
    def derivative(t, x, u, p):
        return (x[1], (u.torque + u.disturbance) / p.inertia)


class Body3Axis(Block):
    """Three-axis body (revised eq 2.27).  I_xx·dω_x/dt = τ_x + dis_x - ω_y·ω_z·(I_zz - I_yy)

    And cyclically for y and z; dθ/dt = ω per axis (small angles, as the
    thesis: the attitude angles are the integrated body rates, no kinematic coupling). The
    inertia is diagonal (products of inertia zero, eq 2.26 -> 2.27).

    Ports
    -----
    torque : in, float64, shape (3,), unit N*m (wheel reaction torques, x y z)
    disturbance : in, float64, shape (3,), unit N*m (external disturbance torques)
    angle : out, float64, shape (3,), unit rad (attitude angles, state)
    rate : out, float64, shape (3,), unit rad/s (body rates ω, state)

    State
    -----
    angle : 3 elements, unit rad, initial ``angle0``;
    rate : 3 elements, unit rad/s, initial ``rate0``.

    Parameters
    ----------
    inertia : array (3,), default [17.0, 15.0, 22.0], unit kg*m^2, each > 0
        (principal moments I_xx, I_yy, I_zz)
    angle0 : array (3,), default [0, 0, 0], unit rad (initial angles)
    rate0 : array (3,), default [0, 0, 0], unit rad/s (initial rates)

    Rate
    ----
    Continuous.

    Feedthrough
    -----------
    None: angle and rate depend on the state only.

    Example
    -------
    ``body: {type: Body3Axis, params: {inertia: [17.0, 15.0, 22.0]}}``
    """

    inputs = (
        In("torque", (3,), "N*m", doc="wheel reaction torques"),
        In("disturbance", (3,), "N*m", doc="external disturbance torques"),
    )
    outputs = (
        Out("angle", (3,), "rad", depends_on=(), doc="attitude angles"),
        Out("rate", (3,), "rad/s", depends_on=(), doc="body rates"),
    )
    params = (
        Vec3Param("inertia", [17.0, 15.0, 22.0], unit="kg*m^2", kind="array", low=0.0,
                  low_open=True, doc="principal moments of inertia"),
        Vec3Param("angle0", [0.0, 0.0, 0.0], unit="rad", kind="array", doc="initial angles"),
        Vec3Param("rate0", [0.0, 0.0, 0.0], unit="rad/s", kind="array", doc="initial rates"),
    )
    states = (StateVar("angle", "rad", "angle0", 3), StateVar("rate", "rad/s", "rate0", 3))
    rate = Rate.continuous()

    @staticmethod
    def output(t, x, u, p):
        return (x[0:3], x[3:6])

    @staticmethod
    def derivative(t, x, u, p):
        wx = x[3]
        wy = x[4]
        wz = x[5]
        ixx = p.inertia[0]
        iyy = p.inertia[1]
        izz = p.inertia[2]
        dwx = (u.torque[0] + u.disturbance[0] - wy * wz * (izz - iyy)) / ixx
        dwy = (u.torque[1] + u.disturbance[1] - wz * wx * (ixx - izz)) / iyy
        dwz = (u.torque[2] + u.disturbance[2] - wx * wy * (iyy - ixx)) / izz
        return (wx, wy, wz, dwx, dwy, dwz)


BLOCKS = (Body1Axis, Body3Axis)
