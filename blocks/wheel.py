"""Reaction-wheel plant (ITHACO Type A, thesis Fig. 2.4 and Table 2.2), one block per sub-block.

The thesis gives the equations (2.8-2.22) and the parameters (Table 2.2) but not the wiring of
Fig. 2.4; the wiring follows shared/reference/reaction_wheel.md section 1.2. Every choice
that the thesis does not state is marked **[R]** (reconstruction) in the block docstrings.

Signal flow of one wheel (all signals scalar per scenario)::

    command --> MotorTorqueControl --current--> EMFTorqueLimiting --v_emf--> (back to MTC)
                 ^  ^         |torque                 ^ v_bus
      v_speed ---+  +-- i_max |                       |
                              v
    MotorDisturbances --ripple--> Rotor <--friction, noise-- BearingFriction
                                    |--speed, angle--> (EMF, limiter, disturbances, friction)
                                    +--reaction_torque--> body

The motor current is a discrete state whose outputs read only the state, which breaks the
algebraic loop I_m -> I_BUS -> V_h -> V_in (reaction_wheel.md 1.6).
"""

from __future__ import annotations

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Out, Param, Rate, StateVar

EMF_DENOMINATOR_EPS_V = 1e-3
"""Smallest magnitude of eq 2.18's denominator (V_bus - v_diode), in volts. The denominator
keeps its sign (zero counts as positive) and is bounded away from zero by this much, so the
singularity at V_bus = 1 V gives large but finite bus currents instead of inf/NaN."""


@ops.kernel_function
def viscous_coefficient(temperature_c, viscous_factor):
    """τ_v(T) = (0.049 - 0.0002·(T + 30))·viscous_factor, N·m·s/rad (eq 2.21 as written,
    ``viscous_factor`` = 10⁻²: 3.84e-4 at T = 23 °C); T in °C."""
    return (0.049 - 0.0002 * (temperature_c + 30.0)) * viscous_factor


@ops.kernel_function
def friction_torque(speed, temperature_c, tau_c, viscous_factor):
    """Bearing friction τ_f = τ_v(T)·ω + τ_c·sgn ω (eq 2.21), N·m; ω in rad/s, T in °C.

    The one home of the friction law: the BearingFriction block, the trim reference of the
    observers and the PID design all call it. **[R]** sgn(0) = 0 (no stiction)."""
    return viscous_coefficient(temperature_c, viscous_factor) * speed + tau_c * np.sign(speed)


@ops.kernel_function
def friction_trim(speed, temperature_c, tau_c, viscous_factor, kt, gd):
    """The command (V) that holds a healthy wheel at ``speed`` (rad/s): its friction
    torque (eq 2.21) over the motor's torque per volt k_t·G_d; 2.105 V at 25 rad/s, 23 °C."""
    return friction_torque(speed, temperature_c, tau_c, viscous_factor) / (kt * gd)


TRIM_PARAMS = (
    Param("temperature_c", 23.0, unit="degC", doc="bearing temperature"),
    Param("tau_c", 0.002, unit="N*m", low=0.0, doc="Coulomb friction"),
    Param("viscous_factor", 0.01, unit="1", low=0.0, doc="10^-2 factor of eq 2.21"),
    Param("kt", 0.029, unit="N*m/A", low=0.0, low_open=True, doc="torque constant k_t"),
    Param("gd", 0.19, unit="A/V", low=0.0, low_open=True, doc="driver gain G_d"),
)
"""The parameters of :func:`friction_trim` (the wheel blocks' defaults), for the blocks that
compute a trim (FrictionTrim, fdi's TrimReference)."""


class MotorTorqueControl(Block):
    """Motor driver current lag.  I_m+ = clip(a·I_m + (1-a)·G_d·V_in, ±I_max), τ_m = k_t·I_m

    With a = exp(-ω_d·T) and V_in = clip(V_c, ±V_limit) - V_spd + V_emf (eqs 2.12, 2.17).

    The thesis states G_d and the -3 dB bandwidth ω_d (Table 2.2) and the ±5 V command range;
    the lag form dI_m/dt = ω_d·(G_d·V_in - I_m) and its exact zero-order-hold discretisation
    are **[R]** (reaction_wheel.md 1.2 item 4, 1.6). The ZOH update is exact for an input held
    over the period and stable for any period. The clip to ±i_max is **[R]**: it is the
    "current fault" knob (reaction_wheel.md 1.5); nominally 1 A, above the 0.95 A full scale,
    so it does not bind. The command clip at ±v_limit is **[R]** (thesis only gives the range).
    Negative i_max is treated as 0.

    current and torque depend on the state only: this breaks the algebraic loop through
    the EMF block.

    Example
    -------
    ``motor: {type: MotorTorqueControl, params: {period_s: 0.01}}``
    """

    inputs = (
        In("command", (), "V", doc="torque command voltage"),
        In("v_speed", (), "V", doc="speed limiter voltage"),
        In("v_emf", (), "V", doc="signed EMF limiting voltage"),
        In("i_max", (), "A", doc="motor current limit"),
    )
    outputs = (
        Out("current", (), "A", depends_on=(), doc="motor current I_m"),
        Out("torque", (), "N*m", depends_on=(), doc="motor torque k_t*I_m"),
    )
    params = (
        Param("gd", 0.19, unit="A/V", low=0.0, low_open=True, doc="driver gain G_d"),
        Param("omega_d", 2000.0, unit="rad/s", low=0.0, low_open=True, doc="driver bandwidth"),
        Param("kt", 0.029, unit="N*m/A", low=0.0, low_open=True, doc="torque constant k_t"),
        Param("v_limit", 5.0, unit="V", low=0.0, low_open=True, doc="command range +-v_limit"),
        Param("period_s", 0.01, unit="s", low=0.0, low_open=True, doc="update period"),
        Param("i0", 0.0, unit="A", doc="initial motor current"),
    )
    states = (StateVar("current", "A", "i0", doc="I_m"),)
    rate = Rate.discrete("period_s")

    @staticmethod
    def output(t, x, u, p):
        current = x[0]
        return (current, p.kt * current)

    @staticmethod
    def update(t, x, u, p, w):
        v_cmd = ops.clip(u.command, -p.v_limit, p.v_limit)
        v_in = v_cmd - u.v_speed + u.v_emf
        a = np.exp(-p.omega_d * p.period_s)
        current = a * x[0] + (1.0 - a) * p.gd * v_in
        i_max = np.maximum(u.i_max, 0.0)
        return (ops.clip(current, -i_max, i_max),)


class SpeedLimiter(Block):
    """Overspeed feedback.  V_spd = k_s·(ω - ω_s·sgn ω)·H_s,  H_s = [|ω| ≥ ω_s]  (eq 2.14)

    The thesis gives H_s (eq 2.14), k_s and ω_s; the dead-zone form (ω - ω_s·sgn ω) is **[R]**
    (the alternative k_s·ω·H_s behaves almost the same at this gain). The output is subtracted
    from the command in MotorTorqueControl. Never active at the thesis's 20-30 rad/s.

    Example
    -------
    ``limiter: {type: SpeedLimiter, params: {omega_s: 690.0}}``
    """

    inputs = (In("speed", (), "rad/s", doc="wheel speed"),)
    outputs = (Out("v_speed", (), "V", depends_on=("speed",), doc="limiter voltage"),)
    params = (
        Param("ks", 95.0, unit="V/(rad/s)", low=0.0, doc="overspeed circuit gain k_s"),
        Param("omega_s", 690.0, unit="rad/s", low=0.0, doc="overspeed threshold"),
    )
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        w = u.speed
        active = np.abs(w) >= p.omega_s
        v = ops.where(active, p.ks * (w - p.omega_s * np.sign(w)), 0.0)
        return (v,)


@ops.kernel_function
def bus_current(speed, current, v_bus, r_b, p_q, ke, v_diode, bus_coeff):
    """I_BUS (A), eq 2.18: [I_m²·R_B + c·|I_m|·V_bus + P_q + ω·I_m·k_e] / (V_bus - V_d), the
    denominator bounded away from 0 by EMF_DENOMINATOR_EPS_V (EMFTorqueLimiting)."""
    d = v_bus - v_diode
    d = ops.where(d >= 0.0, np.maximum(d, EMF_DENOMINATOR_EPS_V),
                  np.minimum(d, -EMF_DENOMINATOR_EPS_V))
    power = current * current * r_b + bus_coeff * np.abs(current) * v_bus + p_q + (
        speed * current * ke)
    return power / d


@ops.kernel_function
def emf_headroom(speed, i_bus, v_bus, r_in, ke, v_diode):
    """Voltage headroom V_h = V_bus - H_b·(I_BUS·R_IN + V_d) - k_e·|ω| (V), H_b = [I_BUS > 0]
    (eq 2.19; EMFTorqueLimiting, **[R]** form). The EMF limit binds where V_h <= 0."""
    h_b = ops.where(i_bus > 0.0, 1.0, 0.0)
    return v_bus - h_b * (i_bus * r_in + v_diode) - ke * np.abs(speed)


@ops.kernel_function
def bus_voltage_for_headroom(v_h, speed, current, drops_on, r_b, r_in, p_q, ke, v_diode,
                             bus_coeff):
    """The V_bus (V) at which a wheel at ``speed`` (rad/s) carrying ``current`` (A) has the
    headroom ``v_h`` (V): :func:`emf_headroom` of :func:`bus_current` solved for V_bus, on
    one branch of H_b. ``drops_on`` true (I_BUS > 0, H_b = 1): the larger root of the
    quadratic (V - C)(V - V_d) = R_IN·(a + b·V), C = V_h + V_d + k_e|ω|,
    a = I²R_B + P_q + ωIk_e, b = c·|I|; -1.0 where it has no root above V_d. ``drops_on``
    false (H_b = 0, V_bus below V_d): V_h + k_e|ω|. Both branches can hold at once (the law
    is not one-to-one in V_bus: 0.375 V and 4 V both leave V_h = -0.35 V at 25 rad/s,
    0.5 A); the caller tells them apart by how they move with the operating point."""
    if not drops_on:
        return v_h + ke * np.abs(speed)
    c = v_h + v_diode + ke * np.abs(speed)
    a = current * current * r_b + p_q + speed * current * ke
    b = bus_coeff * np.abs(current)
    lin = c + v_diode + r_in * b
    disc = lin * lin - 4.0 * (c * v_diode - r_in * a)
    root = 0.5 * (lin + np.sqrt(max(disc, 0.0)))
    return root if disc >= 0.0 and root > v_diode else -1.0


class EMFTorqueLimiting(Block):
    """Back-EMF torque limiting.  V_emf = sgn(ω)·K_f·V_h·H_f(V_h)  (eqs 2.16-2.20)

    V_h = V_bus - H_b(I_BUS)·(I_BUS·R_IN + V_d) - k_e·|ω| and
    I_BUS = [I_m²·R_B + c·|I_m|·V_bus + P_q + ω·I_m·k_e] / (V_bus - V_d)  (eq 2.18).

    Thesis: eq 2.18 (I_BUS), eq 2.19 (H_b = 1 for I_BUS > 0), eq 2.20 (H_f = 1 for V ≤ 0),
    K_f, R_IN, P_q, R_B, the 1 V reverse-polarity diode and the 0.04 coefficient. How they
    combine is **[R]** (reaction_wheel.md 1.2 item 3):

    * **[R]** headroom V_h = V_bus - H_b·(I_BUS·R_IN + V_d) - k_e·|ω| (|ω| so the limit acts in
      both spin directions; the variant that also subtracts |I_m|·R_B is not used);
    * **[R]** V_emf = sgn(ω)·K_f·V_h·H_f: V_h ≤ 0 when active, so the signed feedback opposes
      torque that would increase |ω| (braking); it is *added* to the command in
      MotorTorqueControl. It jumps at ω = 0 when V_h < 0 (np.sign(0) = 0).
    * **[R]** the "1" in eq 2.18's denominator (V_bus - 1) is taken to be the diode drop
      ``v_diode`` (it is 1 V in the thesis).
    * Singularity: the denominator d = V_bus - V_d keeps its sign (d = 0 counts as positive)
      and its magnitude is bounded below by EMF_DENOMINATOR_EPS_V = 1e-3 V, so V_bus = 1 V
      gives finite (large) outputs.
    * ``valid`` is 0.0 for V_d ≤ V_bus < ``v_valid_min`` (1.6 V): there the explicit use of
      the previous step's current is an iteration with gain > 1 and the wheel chatters
      (reaction_wheel.md 1.7); it is 1.0 elsewhere. Below V_d, I_BUS < 0 switches the drops
      off (H_b = 0), which is how the thesis's 0 and 0.5 V faults behave.

    Reference numbers (I_m = 0.400 A, ω = 25 rad/s): V_h ≈ +5.2, +1.4, -2.4, -7.0 V at
    V_bus = 8, 5, 3, 2 V; -0.23 V at 0.5 V (H_b = 0).

    Example
    -------
    ``emf: {type: EMFTorqueLimiting, params: {k_f: 0.5}}``
    """

    inputs = (
        In("speed", (), "rad/s", doc="wheel speed"),
        In("current", (), "A", doc="motor current"),
        In("v_bus", (), "V", doc="bus voltage"),
    )
    outputs = (
        Out("v_emf", (), "V", depends_on=("speed", "current", "v_bus"), doc="EMF limiting"),
        Out("bus_current", (), "A", depends_on=("speed", "current", "v_bus"), doc="I_BUS"),
        Out("valid", (), "1", depends_on=("v_bus",), doc="1 inside model validity"),
        Out("headroom", (), "V", depends_on=("speed", "current", "v_bus"), doc="V_h"),
    )
    params = (
        Param("r_b", 2.0, unit="ohm", low=0.0, doc="bridge resistance R_B"),
        Param("r_in", 2.0, unit="ohm", low=0.0, doc="input resistance R_IN"),
        Param("p_q", 3.0, unit="W", low=0.0, doc="quiescent power P_q"),
        Param("ke", 0.029, unit="V/(rad/s)", low=0.0, doc="back-EMF constant k_e"),
        Param("k_f", 0.5, unit="V/V", low=0.0, doc="voltage feedback gain K_f"),
        Param("v_diode", 1.0, unit="V", low=0.0, doc="reverse-polarity diode drop"),
        Param("bus_coeff", 0.04, unit="1", low=0.0, doc="0.04 coefficient of eq 2.18"),
        Param("v_valid_min", 1.6, unit="V", low=0.0, doc="top of the invalid V_bus band"),
    )
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        w = u.speed
        v_bus = u.v_bus
        i_bus = bus_current(w, u.current, v_bus, p.r_b, p.p_q, p.ke, p.v_diode, p.bus_coeff)
        v_h = emf_headroom(w, i_bus, v_bus, p.r_in, p.ke, p.v_diode)
        h_f = ops.where(v_h <= 0.0, 1.0, 0.0)
        v_emf = np.sign(w) * p.k_f * v_h * h_f
        invalid = (v_bus >= p.v_diode) & (v_bus < p.v_valid_min)
        valid = ops.where(invalid, 0.0, 1.0)
        return (v_emf, i_bus, valid, v_h)


class MotorDisturbances(Block):
    """Step-averaged torque ripple and cogging.  τ_rip = (s_r·B·τ_m + C)·<sin Nθ>

    <sin Nθ> = (1/T)·∫₀ᵀ sin(N·(θ + ω·s)) ds = sin(Nθ + Nω·T/2)·sinc(Nω·T/2).

    The thesis says the ripple is approximated by a pure sine at the commutation rate and that
    cogging (C = 0) is ignored. **[R]**: B is taken as the sine *amplitude* relative to τ_m
    (15.6 % rms, against the thesis's "about 7 % rms" for an ideal motor; B may really be
    peak-to-peak). **[R]**: the exact average over the coming step, assuming ω constant over
    it, replaces the point value so that the 143 Hz ripple (N·ω at 25 rad/s) does not alias
    into the sampled torque (reaction_wheel.md 1.6-1.7). For |Nω·T/2| < 1e-4 the sinc is
    replaced by its series 1 - y²/6. ``ripple_scale`` multiplies the ripple term only (the
    thesis's ripple-noise robustness study raises it).

    Example
    -------
    ``ripple: {type: MotorDisturbances, params: {ripple_b: 0.22, period_s: 0.01}}``
    """

    inputs = (
        In("tau_m", (), "N*m", doc="motor torque"),
        In("theta", (), "rad", doc="wheel angle"),
        In("omega", (), "rad/s", doc="wheel speed"),
    )
    outputs = (
        Out("ripple", (), "N*m", depends_on=("tau_m", "theta", "omega"), doc="ripple torque"),
    )
    params = (
        Param("ripple_b", 0.22, unit="1", low=0.0, doc="torque ripple coefficient B"),
        Param("poles", 36, unit="1", kind="int", low=1.0, doc="number of motor poles N"),
        Param("cogging_c", 0.0, unit="N*m", doc="cogging torque amplitude C"),
        Param("ripple_scale", 1.0, unit="1", low=0.0, doc="multiplier on the ripple term"),
        Param("period_s", 0.01, unit="s", low=0.0, low_open=True, doc="averaging period"),
    )
    rate = Rate.discrete("period_s")

    @staticmethod
    def output(t, x, u, p):
        half = 0.5 * p.poles * u.omega * p.period_s
        small = np.abs(half) < 1e-4
        safe = ops.where(small, 1.0, half)  # no 0/0 in the branch that is not taken
        sinc = ops.where(small, 1.0 - half * half / 6.0, np.sin(safe) / safe)
        mean_sin = np.sin(p.poles * u.theta + half) * sinc
        ripple = (p.ripple_scale * p.ripple_b * u.tau_m + p.cogging_c) * mean_sin
        return (ripple,)

    @staticmethod
    def update(t, x, u, p, w):
        return ()  # no state


class BearingFriction(Block):
    """Bearing friction and noise.  τ_f = τ_v(T)·ω + τ_c·sgn ω,  τ_a = J·θ_a·ω_a²·sin(ω_a·t)

    τ_v = (0.049 - 0.0002·(T + 30))·10⁻² (eq 2.21); τ_a (eq 2.22) is multiplied by s_n.

    Eq 2.21 is used as the thesis writes it, **including the 10⁻² factor** (``viscous_factor``),
    flagged: τ_v = 3.84e-4 N*m/(rad/s) at 23 °C, which is physically large (at 690 rad/s
    τ_v·ω ≈ 0.26 N*m, ~10× the motor's maximum torque) but is what makes the thesis's
    current-fault pattern come out (reaction_wheel.md 1.5). Coulomb friction follows the
    thesis (twice rolling friction, breakaway ignored); **[R]** sgn(0) = 0, so there is no
    friction at exactly zero speed (no stiction model). **[R]** torque noise is the thesis's
    deterministic sine (Bialke's original is filtered random noise), zero phase.
    ``noise_scale`` multiplies τ_a (robustness studies).

    Example
    -------
    ``friction: {type: BearingFriction, params: {temperature_c: 23.0}}``
    """

    inputs = (In("speed", (), "rad/s", doc="wheel speed"),)
    outputs = (
        Out("friction", (), "N*m", depends_on=("speed",), doc="friction torque"),
        Out("noise", (), "N*m", depends_on=(), doc="bearing torque noise"),
    )
    params = (
        Param("temperature_c", 23.0, unit="degC", doc="wheel temperature"),
        Param("tau_c", 0.002, unit="N*m", low=0.0, doc="Coulomb friction"),
        Param("viscous_factor", 0.01, unit="1", low=0.0, doc="10^-2 factor of eq 2.21"),
        Param("wheel_inertia", 0.0077, unit="kg*m^2", low=0.0, low_open=True, doc="J"),
        Param("theta_a", 0.05, unit="rad", doc="torque noise angle deviation"),
        Param("omega_a", 0.2, unit="rad/s", doc="torque noise frequency"),
        Param("noise_scale", 1.0, unit="1", low=0.0, doc="multiplier on the torque noise"),
    )
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        friction = friction_torque(u.speed, p.temperature_c, p.tau_c, p.viscous_factor)
        noise = (p.noise_scale * p.wheel_inertia * p.theta_a * p.omega_a * p.omega_a
                 * np.sin(p.omega_a * t))
        return (friction, noise)


class FrictionTrim(Block):
    """Friction trim.  u_trim = τ_f(ω0, T)/(k_t·G_d) = (τ_v(T)·ω0 + τ_c·sgn ω0)/(k_t·G_d)

    The command voltage whose motor torque balances the bearing friction (eq 2.21,
    :func:`friction_torque`) at the wheel's initial speed ω0 and temperature T: a held wheel
    stays at ω0 (2.105 V at 25 rad/s and 23 °C; −2.105 V at −25 rad/s; ±0.363 V, the
    Coulomb part alone, just off zero; 0 at exactly 0: **[R]** sgn(0) = 0, as in
    :func:`friction_torque`). The PID starts from it.
    In wheel.yaml it takes the wheel's ``omega0`` and ``temperature_c`` (so an override of
    either moves the trim with it); the other defaults are BearingFriction's and
    MotorTorqueControl's.

    Example
    -------
    ``trim: {type: FrictionTrim, params: {omega0: 25.0, temperature_c: 23.0}}``
    """

    inputs = ()
    outputs = (Out("trim", (), "V", depends_on=(), doc="friction trim at omega0"),)
    params = (Param("omega0", 25.0, unit="rad/s", doc="initial wheel speed"), *TRIM_PARAMS)
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        return (friction_trim(p.omega0, p.temperature_c, p.tau_c, p.viscous_factor, p.kt,
                              p.gd),)


class Rotor(Block):
    """Flywheel dynamics.  J·dω/dt = τ_m + τ_rip - τ_f + τ_a,  dθ/dt = ω,  τ_z = -J·dω/dt

    H_z = J·ω (eq 2.8), τ_z = -τ_n (eq 2.9), τ_n = J·dω/dt (eq 2.10).

    The net torque sums the motor, ripple, friction (subtracted) and noise torques
    (reaction_wheel.md 1.2 item 7); the reaction torque on the body is its negative (eq 2.9).

    Example
    -------
    ``rotor: {type: Rotor, params: {omega0: 25.0}}``
    """

    inputs = (
        In("motor_torque", (), "N*m", doc="motor torque"),
        In("ripple", (), "N*m", doc="ripple and cogging torque"),
        In("friction", (), "N*m", doc="friction torque (subtracted)"),
        In("noise", (), "N*m", doc="bearing torque noise"),
    )
    outputs = (
        Out("speed", (), "rad/s", depends_on=(), doc="wheel speed"),
        Out("angle", (), "rad", depends_on=(), doc="wheel angle"),
        Out("momentum", (), "N*m*s", depends_on=(), doc="wheel angular momentum J*omega"),
        Out("reaction_torque", (), "N*m",
            depends_on=("motor_torque", "ripple", "friction", "noise"),
            doc="reaction torque on the body, -J*domega/dt"),
    )
    params = (
        Param("wheel_inertia", 0.0077, unit="kg*m^2", low=0.0, low_open=True, doc="J"),
        Param("omega0", 25.0, unit="rad/s", doc="initial wheel speed"),
        Param("theta0", 0.0, unit="rad", doc="initial wheel angle"),
    )
    states = (StateVar("speed", "rad/s", "omega0", doc="ω"),
              StateVar("angle", "rad", "theta0", doc="θ"))
    rate = Rate.continuous()

    @staticmethod
    def output(t, x, u, p):
        speed = x[0]
        angle = x[1]
        net = u.motor_torque + u.ripple - u.friction + u.noise
        return (speed, angle, p.wheel_inertia * speed, -net)

    @staticmethod
    def derivative(t, x, u, p):
        net = u.motor_torque + u.ripple - u.friction + u.noise
        return (net / p.wheel_inertia, x[0])


BLOCKS = (
    MotorTorqueControl,
    SpeedLimiter,
    EMFTorqueLimiting,
    MotorDisturbances,
    BearingFriction,
    Rotor,
    FrictionTrim,
)
