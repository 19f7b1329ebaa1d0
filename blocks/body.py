"""Satellite body dynamics: one decoupled axis (eq 2.29); three axes, a gyrostat (or eq 2.27)."""

from __future__ import annotations

import numpy as np

from acsflow.blocks import ops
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
    states = (StateVar("angle", "rad", "angle0", doc="θ"),
              StateVar("rate", "rad/s", "rate0", doc="Ω"))
    rate = Rate.continuous()

    @staticmethod
    def output(t, x, u, p):
        return (x[0], x[1])

    @staticmethod
    def derivative(t, x, u, p):
        return (x[1], (u.torque + u.disturbance) / p.inertia)


@ops.kernel_function
def quaternion_321(roll, pitch, yaw):
    """Unit quaternion (q0, q1, q2, q3), scalar first, of the 3-2-1 (yaw, pitch, roll) Euler
    angles in rad: q = q_z(yaw) ⊗ q_y(pitch) ⊗ q_x(roll)."""
    cr, sr = np.cos(0.5 * roll), np.sin(0.5 * roll)
    cp, sp = np.cos(0.5 * pitch), np.sin(0.5 * pitch)
    cy, sy = np.cos(0.5 * yaw), np.sin(0.5 * yaw)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def attitude0(angle0, gyrostat):
    """The initial attitude state of angles ``angle0`` (rad): the 3-2-1 quaternion, or
    (1, angle0/2) for the thesis body (``gyrostat`` 0), whose state is small angles."""
    if gyrostat > 0.5:
        return np.array(quaternion_321(angle0[0], angle0[1], angle0[2]))
    return np.concatenate([[1.0], 0.5 * angle0])


class Body3Axis(Block):
    """Three-axis body with three wheels (a gyrostat).  I·dω/dt = τ_w + τ_ext − ω×(I·ω + h_w)

    τ_w = −dh_w/dt are the wheels' reaction torques (``torque``), h_w = J·Ω their momenta
    (``wheel_momentum``, wheel axes along the body axes), τ_ext the external torques
    (``disturbance``: environment and momentum dumping). The attitude is a quaternion,
    dq/dt = ½·q⊗(0, ω) (scalar first, body rates; no singularity), held on the unit sphere by
    the constraint term k_n·(1 − |q|²)·q (**[R]** k_n = ``k_norm``) and normalised in the
    outputs. ``angle`` gives roll, pitch, yaw (3-2-1 Euler angles, each in (−π, π], pitch in
    [−π/2, π/2]). ``error`` is the rotation vector from the attitude to the commanded one
    (the ``setpoint`` roll, pitch, yaw, 3-2-1), from the error quaternion q_e = q_c*⊗q taken
    with q_e0 ≥ 0, i.e. the shortest rotation: for small angles e ≈ setpoint − angle, the
    thesis's error. ``momentum`` is the total angular momentum I·ω + h_w in body axes (its
    inertial image is conserved without external torque).

    ``gyrostat: false`` gives the thesis's body for side-by-side runs: the revised eq 2.27,
    I_xx·dω_x/dt = τ_x + dis_x − ω_y·ω_z·(I_zz − I_yy) (cyclic; no h_w term), and small-angle
    kinematics dθ/dt = ω. It keeps the same state layout, q = (1, θ/2) unnormalised (the
    linearised quaternion kinematics), so angle = θ and error = setpoint − θ come out bit for
    bit as the integrated rates. One block with a switch rather than two block types: the
    diagrams, ports and logs stay the same and ``--set body.gyrostat=false`` switches.
    The inertia is diagonal (principal axes, eq 2.26 -> 2.27).

    Example
    -------
    ``body: {type: Body3Axis, params: {inertia: [17.0, 15.0, 22.0]}}``
    """

    inputs = (
        In("torque", (3,), "N*m", doc="wheel reaction torques"),
        In("wheel_momentum", (3,), "N*m*s", doc="wheel momenta J*Omega"),
        In("disturbance", (3,), "N*m", doc="external torques"),
        In("setpoint", (3,), "rad", doc="commanded roll, pitch, yaw"),
    )
    outputs = (
        Out("angle", (3,), "rad", depends_on=(), doc="roll, pitch, yaw"),
        Out("rate", (3,), "rad/s", depends_on=(), doc="body rates"),
        Out("error", (3,), "rad", depends_on=("setpoint",), doc="attitude error"),
        Out("momentum", (3,), "N*m*s", depends_on=("wheel_momentum",),
            doc="total angular momentum, body axes"),
    )
    params = (
        Vec3Param("inertia", [17.0, 15.0, 22.0], unit="kg*m^2", kind="array", low=0.0,
                  low_open=True, doc="principal moments of inertia"),
        Vec3Param("angle0", [0.0, 0.0, 0.0], unit="rad", kind="array", doc="initial angles"),
        Vec3Param("rate0", [0.0, 0.0, 0.0], unit="rad/s", kind="array", doc="initial rates"),
        Param("gyrostat", True, unit="1", kind="bool", doc="false: thesis eq 2.27 body"),
        Param("k_norm", 1.0, unit="1/s", low=0.0, doc="quaternion norm restoring gain [R]"),
    )
    states = (StateVar("attitude", "1", lambda p: attitude0(p.angle0, p.gyrostat), 4,
                       doc="q, scalar first: the 3-2-1 quaternion of angle0, or (1, angle0/2) "
                           "with gyrostat false"),
              StateVar("rate", "rad/s", "rate0", 3, doc="ω"))
    rate = Rate.continuous()

    @staticmethod
    def output(t, x, u, p):
        gyro = p.gyrostat > 0.5
        n = np.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3])
        q0, q1, q2, q3 = x[0] / n, x[1] / n, x[2] / n, x[3] / n
        roll = np.arctan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
        pitch = np.arcsin(ops.clip(2.0 * (q0 * q2 - q3 * q1), -1.0, 1.0))
        yaw = np.arctan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
        # error quaternion q_e = q_c* ⊗ q, then the rotation vector back to q_c
        c0, c1, c2, c3 = quaternion_321(u.setpoint[0], u.setpoint[1], u.setpoint[2])
        e0 = c0 * q0 + c1 * q1 + c2 * q2 + c3 * q3
        e1 = c0 * q1 - q0 * c1 - (c2 * q3 - c3 * q2)
        e2 = c0 * q2 - q0 * c2 - (c3 * q1 - c1 * q3)
        e3 = c0 * q3 - q0 * c3 - (c1 * q2 - c2 * q1)
        s = ops.where(e0 < 0.0, -1.0, 1.0)  # shortest rotation
        ev = np.sqrt(e1 * e1 + e2 * e2 + e3 * e3)
        a0 = np.abs(e0)
        tiny = ev < 1e-12
        scale = -s * ops.where(tiny, 2.0 / np.maximum(a0, 1e-300),
                               2.0 * np.arctan2(ev, a0) / ops.where(tiny, 1.0, ev))
        th0, th1, th2 = 2.0 * x[1], 2.0 * x[2], 2.0 * x[3]  # small-angle (thesis) angles
        h0 = p.inertia[0] * x[4] + u.wheel_momentum[0]
        h1 = p.inertia[1] * x[5] + u.wheel_momentum[1]
        h2 = p.inertia[2] * x[6] + u.wheel_momentum[2]
        return (ops.vector(ops.where(gyro, roll, th0), ops.where(gyro, pitch, th1),
                           ops.where(gyro, yaw, th2)),
                ops.vector(x[4], x[5], x[6]),
                ops.vector(ops.where(gyro, scale * e1, u.setpoint[0] - th0),
                           ops.where(gyro, scale * e2, u.setpoint[1] - th1),
                           ops.where(gyro, scale * e3, u.setpoint[2] - th2)),
                ops.vector(h0, h1, h2))

    @staticmethod
    def derivative(t, x, u, p):
        g = p.gyrostat  # 1.0 or 0.0: the wheel-momentum and full kinematics terms on or off
        q0, q1, q2, q3 = x[0], x[1], x[2], x[3]
        wx, wy, wz = x[4], x[5], x[6]
        ixx, iyy, izz = p.inertia[0], p.inertia[1], p.inertia[2]
        hx, hy, hz = u.wheel_momentum[0], u.wheel_momentum[1], u.wheel_momentum[2]
        dwx = (u.torque[0] + u.disturbance[0] - wy * wz * (izz - iyy)
               - g * (wy * hz - wz * hy)) / ixx
        dwy = (u.torque[1] + u.disturbance[1] - wz * wx * (ixx - izz)
               - g * (wz * hx - wx * hz)) / iyy
        dwz = (u.torque[2] + u.disturbance[2] - wx * wy * (iyy - ixx)
               - g * (wx * hy - wy * hx)) / izz
        # dq/dt = ½ q ⊗ (0, ω) + k_n (1 - |q|²) q; thesis: (0, ω/2)
        k = g * p.k_norm * (1.0 - (q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3))
        dq0 = g * (-0.5 * (q1 * wx + q2 * wy + q3 * wz) + k * q0)
        dq1 = g * (0.5 * (q0 * wx + q2 * wz - q3 * wy) + k * q1) + (1.0 - g) * 0.5 * wx
        dq2 = g * (0.5 * (q0 * wy - q1 * wz + q3 * wx) + k * q2) + (1.0 - g) * 0.5 * wy
        dq3 = g * (0.5 * (q0 * wz + q1 * wy - q2 * wx) + k * q3) + (1.0 - g) * 0.5 * wz
        return (dq0, dq1, dq2, dq3, dwx, dwy, dwz)


BLOCKS = (Body1Axis, Body3Axis)
