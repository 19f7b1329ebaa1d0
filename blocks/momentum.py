"""Momentum management: dumping the wheels' momentum with an external (magnetorquer) torque."""

from __future__ import annotations

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Out, Param, Rate
from acsflow.blocks.body import Vec3Param


@ops.kernel_function
def dump_law(excess, rate, gain, deadband, damping, inertia):
    """One axis's dump torque before its bound, N·m: −k·dz(excess, δ) − c·I·ω, with the
    momentum excess H − H_ref in N·m·s and the body rate ω in rad/s (MomentumDump and
    ArrayMomentumDump)."""
    return -gain * (excess - ops.clip(excess, -deadband, deadband)) - damping * inertia * rate


class MomentumDump(Block):
    """Momentum dumping.  τ_d = clip(−k·dz(H − J·Ω_ref, δ) − c·I·ω, ±τ_max) per axis, if enabled

    dz(x, δ) = x − clip(x, ±δ) = sgn(x)·max(|x| − δ, 0) is a dead zone. H is the total
    angular momentum of body and wheels in body axes (Body3Axis.momentum), J·Ω_ref the
    momentum the wheels should hold: Ω_ref = clip(speed_ref, ±ref_max), the reference
    speeds (in the diagrams the initial wheel speeds, so the friction trims stay valid)
    capped at the momentum-bias ceiling ref_max. The torque is applied to the body as an external
    torque; the attitude loop holds the body, so the wheels take the torque up and their
    momentum relaxes towards the dead zone's edge with time constant 1/k. Under a
    sustained external torque τ_e the wheels settle (δ + |τ_e|/k)/J off Ω_ref (15.6 rad/s
    for 1e-4 N·m at the defaults) while |τ_e| < τ_max. Internal exchanges (a wheel slowed
    by its friction under a current fault) leave H unchanged and are not fought, unlike a
    law on the wheel momenta alone. The dead zone keeps the dump silent in ordinary
    operation: a few-degree slew turns the inertially fixed H in body axes by up to
    ~0.03 N·m·s (3-4 rad/s of wheel speed), which a dump without it would turn into a
    sustained ~1e-4 N·m load on the wheels after every setpoint change.

    The rate term −c·I·ω (body rates ω, principal inertia I) is the magnetorquers' safe-mode
    damping: a wheel that cannot follow its command (current limit below its friction at
    its speed, section 4's 1 -> 0.4 A and 0.3 A faults) sheds its momentum into the body,
    which then turns at ΔH/I with nothing in the attitude loop to stop it; H is unchanged,
    so the momentum law above does not see it. The rate term stops that drift with time
    constant 1/c while unsaturated (the attitude then waits off its setpoint until the
    wheel is back: ~9.5° for the 0.058 N·m·s a yaw wheel sheds at 1 -> 0.3 A, bounded by
    τ_max), instead of a tumble whose rotating wheel momenta load the healthy axes. In
    ordinary operation it is ~9 % of the PID's own rate gain (K_d·k_t·G_d/I ≈ 0.33 1/s).
    The dead zone must hold that shed momentum too: outside it the momentum law pushes the
    drifting body on against the rate term (δ = 0.05 gave a steady 0.4°/min yaw drift).

    **[R]** The ceiling ref_max = 30 rad/s is chosen here (docs/envelope.md 6). The wheel's top
    speed at 8 V is ~62 rad/s; around Ω_ref it moves by the dead zone (13 rad/s), a sustained
    1e-4 N·m (2.6), the orbital part (3.5) and a 20° slew (~7), so Ω_ref must stay below
    ~36 rad/s. Without the cap a wheel started at 47-60 rad/s was held there, ran into its
    top speed under a sustained torque and lost the attitude for good (the first envelope
    campaign: 10-90 % of the fault-free time of 8 of 50 scenarios off by more than 10°).

    **[R]** The rate term and c = 0.03 1/s are chosen here (docs/plant.md: F1/F2 cases 1-3).

    **[R]** The thesis has no momentum management. Magnetorquers (dipole m in the
    geomagnetic field B, τ = m×B) cannot torque along B; over an orbit the field direction
    turns, so a bounded proportional law on all three axes is the usual orbit-averaged
    model. Gain k = 5e-3 1/s (a 200-s time constant, 40x slower than the attitude loop's
    0.2 1/s zero) and τ_max = 5e-4 N·m per axis (about 15 A·m² in a 3e-5 T field, five
    times the ±1e-4 N·m sustained torques it must hold) and δ = 0.1 N·m·s (13 rad/s of
    wheel speed, a fifth of the wheel's 0.512 N·m·s capacity) are chosen here.

    Example
    -------
    ``dump: {type: MomentumDump, params: {speed_ref: [25.0, 25.0, 25.0], damping: 0.03}}``
    """

    inputs = (In("momentum", (3,), "N*m*s", doc="total angular momentum, body axes"),
              In("rate", (3,), "rad/s", doc="body rates"))
    outputs = (Out("torque", (3,), "N*m", depends_on=("momentum", "rate"),
                   doc="dumping torque"),)
    params = (
        Param("enabled", True, unit="1", kind="bool", doc="momentum dumping on"),
        Param("gain", 5e-3, unit="1/s", low=0.0, doc="proportional gain k [R]"),
        Param("torque_max", 5e-4, unit="N*m", low=0.0, doc="torque bound per axis [R]"),
        Param("deadband", 0.1, unit="N*m*s", low=0.0, doc="dead zone per axis [R]"),
        Vec3Param("speed_ref", [25.0, 25.0, 25.0], unit="rad/s", kind="array",
                  doc="wheel reference speeds"),
        Param("ref_max", 30.0, unit="rad/s", low=0.0, low_open=True,
              doc="ceiling on the reference speeds' magnitude [R]"),
        Param("wheel_inertia", 0.0077, unit="kg*m^2", low=0.0, low_open=True, doc="J"),
        Param("damping", 0.03, unit="1/s", low=0.0, doc="rate damping gain c [R]"),
        Vec3Param("inertia", [17.0, 15.0, 22.0], unit="kg*m^2", kind="array", low=0.0,
                  low_open=True, doc="body principal moments of inertia"),
    )
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        k, j, d, m = p.enabled * p.gain, p.wheel_inertia, p.deadband, p.torque_max
        c = p.enabled * p.damping
        r = p.ref_max
        ex = u.momentum[0] - j * ops.clip(p.speed_ref[0], -r, r)
        ey = u.momentum[1] - j * ops.clip(p.speed_ref[1], -r, r)
        ez = u.momentum[2] - j * ops.clip(p.speed_ref[2], -r, r)
        # dead zone, gain, rate damping, bound
        tx = ops.clip(dump_law(ex, u.rate[0], k, d, c, p.inertia[0]), -m, m)
        ty = ops.clip(dump_law(ey, u.rate[1], k, d, c, p.inertia[1]), -m, m)
        tz = ops.clip(dump_law(ez, u.rate[2], k, d, c, p.inertia[2]), -m, m)
        return (ops.vector(tx, ty, tz),)


BLOCKS = (MomentumDump,)
