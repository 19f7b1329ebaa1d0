"""Momentum management: dumping the wheels' momentum with an external (magnetorquer) torque."""

from __future__ import annotations

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Out, Param, Rate
from acsflow.blocks.body import Vec3Param


class MomentumDump(Block):
    """Momentum dumping.  τ_d = clip(−k·dz(H − J·Ω_ref, δ), ±τ_max) per axis, if enabled

    dz(x, δ) = x − clip(x, ±δ) = sgn(x)·max(|x| − δ, 0) is a dead zone. H is the total
    angular momentum of body and wheels in body axes (Body3Axis.momentum), J·Ω_ref the
    momentum the wheels
    should hold (their reference speeds Ω_ref, in the diagrams the initial wheel speeds, so
    the friction trims stay valid). The torque is applied to the body as an external
    torque; the attitude loop holds the body, so the wheels take the torque up and their
    momentum relaxes towards the dead zone's edge with time constant 1/k. Under a
    sustained external torque τ_e the wheels settle (δ + |τ_e|/k)/J off Ω_ref (9.1 rad/s
    for 1e-4 N·m at the defaults) while |τ_e| < τ_max. Internal exchanges (a wheel slowed
    by its friction under a current fault) leave H unchanged and are not fought, unlike a
    law on the wheel momenta alone. The dead zone keeps the dump silent in ordinary
    operation: a few-degree slew turns the inertially fixed H in body axes by up to
    ~0.03 N·m·s (3-4 rad/s of wheel speed), which a dump without it would turn into a
    sustained ~1e-4 N·m load on the wheels after every setpoint change.

    **[R]** The thesis has no momentum management. Magnetorquers (dipole m in the
    geomagnetic field B, τ = m×B) cannot torque along B; over an orbit the field direction
    turns, so a bounded proportional law on all three axes is the usual orbit-averaged
    model. Gain k = 5e-3 1/s (a 200-s time constant, 40x slower than the attitude loop's
    0.2 1/s zero) and τ_max = 5e-4 N·m per axis (about 15 A·m² in a 3e-5 T field, five
    times the ±1e-4 N·m sustained torques it must hold) and δ = 0.05 N·m·s (6.5 rad/s of
    wheel speed, a tenth of the wheel's 0.512 N·m·s capacity) are chosen here.

    Ports
    -----
    momentum : in, float64, shape (3,), unit N*m*s (total angular momentum H, body axes)
    torque : out, float64, shape (3,), unit N*m (dumping torque τ_d on the body)

    State
    -----
    None.

    Parameters
    ----------
    enabled : bool, default true (false: τ_d = 0)
    gain : float, default 5e-3, unit 1/s, >= 0 (proportional gain k) [R]
    torque_max : float, default 5e-4, unit N*m, >= 0 (bound τ_max per axis) [R]
    deadband : float, default 0.05, unit N*m*s, >= 0 (dead zone δ per axis) [R]
    speed_ref : array (3,), default [25, 25, 25], unit rad/s (wheel reference speeds Ω_ref)
    wheel_inertia : float, default 0.0077, unit kg*m^2, > 0 (wheel inertia J)

    Rate
    ----
    Inherited.

    Feedthrough
    -----------
    torque depends on momentum.

    Example
    -------
    ``dump: {type: MomentumDump, params: {speed_ref: [25.0, 25.0, 25.0]}}``
    """

    inputs = (In("momentum", (3,), "N*m*s", doc="total angular momentum, body axes"),)
    outputs = (Out("torque", (3,), "N*m", depends_on=("momentum",), doc="dumping torque"),)
    params = (
        Param("enabled", True, unit="1", kind="bool", doc="momentum dumping on"),
        Param("gain", 5e-3, unit="1/s", low=0.0, doc="proportional gain k"),
        Param("torque_max", 5e-4, unit="N*m", low=0.0, doc="torque bound per axis"),
        Param("deadband", 0.05, unit="N*m*s", low=0.0, doc="dead zone per axis"),
        Vec3Param("speed_ref", [25.0, 25.0, 25.0], unit="rad/s", kind="array",
                  doc="wheel reference speeds"),
        Param("wheel_inertia", 0.0077, unit="kg*m^2", low=0.0, low_open=True, doc="J"),
    )
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        k, j, d, m = p.enabled * p.gain, p.wheel_inertia, p.deadband, p.torque_max
        ex = u.momentum[0] - j * p.speed_ref[0]
        ey = u.momentum[1] - j * p.speed_ref[1]
        ez = u.momentum[2] - j * p.speed_ref[2]
        tx = ops.clip(-k * (ex - ops.clip(ex, -d, d)), -m, m)  # dead zone, gain, bound
        ty = ops.clip(-k * (ey - ops.clip(ey, -d, d)), -m, m)
        tz = ops.clip(-k * (ez - ops.clip(ez, -d, d)), -m, m)
        return (ops.vector(tx, ty, tz),)


BLOCKS = (MomentumDump,)
