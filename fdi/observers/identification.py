"""Fault identification: the bus voltage (V) and current limit (A) a declared fault left.

The physics residual r = τ − τ̂ of a 6-s sample (PhysicsWheelObserver) is the motor torque
the wheel did not deliver: with the commanded current G_d·ū and the delivered current
I = G_d·ū − r/k_t (MotorTorqueControl in steady state), r = k_t·(G_d·ū − I). A fault shows
only where it binds, and each of the two faults the wheel model has binds in its own way:

* **current limit** (MotorTorqueControl's clip): |I| = i_max < |G_d·ū|, so the deficit
  r has the sign of ū and i_max = |I|;
* **bus voltage** (EMFTorqueLimiting): the headroom V_h goes negative and the feedback
  V_emf = sgn(ω)·K_f·V_h takes I/G_d − ū = V_emf, so r has the sign of ω,
  V_h = −r·sgn(ω)/(k_t·G_d·K_f), and V_bus follows from V_h, ω and I by inverting the
  wheel's own headroom law (blocks.wheel.bus_voltage_for_headroom of emf_headroom). The
  law is not one-to-one: one V_h has a root with the input drops on (V_bus > V_d) and
  possibly one below the diode (drops off, 0..1 V); they are two hypotheses.

A sample is *binding* when the current deficit |r|/k_t is at least ``margin`` and the wheel
turns (|ω̄| ≥ ``min_speed``); each hypothesis takes the binding samples it fits (its sign
rule, its branch's range: the below-diode root ≥ −``low_tolerance``); one binding sample
that does not fit rules it out until the flag falls (while ū and ω share a sign both kinds
fit; a decelerating wheel tells them apart). The estimates are the means over the binding
samples since the detector's flag rose (the sums are cleared while it is down), the
uncertainties their standard errors (per-sample spread, at least the residual noise
``residual_sigma`` carried through, over √n). Both V_bus branches alive: the below-diode
one (the lower V_bus, the lower capability), unless the drops-on one is steadier by
``spread_ratio``; while they are within ``spread_ratio`` as steady (one operating point
cannot tell them apart) the sigma is widened to the gap between them. Measured
(docs/recovery.md): the drops-on preference put 8 -> 0 V and 0.5 V at 3.7-4.1 V. A fault that does
not bind at the wheel's operating point (1 -> 0.6 A on a wheel holding 0.44 A; 8 -> 5 V at
25 rad/s) gives no binding sample: ``identifiable`` stays 0 and the outputs hold the nominal
values, instead of a guess.

``capability`` (Reconfiguration's derating input) is the fraction of the full-command
current the wheel still delivers under the identified fault, except below ``v_bus_min``
(1.6 V, EMFTorqueLimiting's ``v_valid_min``): there the thesis's law is not the wheel's
(below the 1-V diode eq 2.18's bus current turns negative, the drops switch off and only
K_f·k_e·|ω| is lost: V_bus 0 would leave 0.93 of the torque at 25 rad/s, reaction_wheel.md
1.4; 1-1.6 V is the law's invalid band), and a bus that low is taken as no supply: the
capability is 0 and a lost wheel (V_bus 0) goes out **[R]**.

``kind`` names the kind the samples support: 1 bus voltage, 2 current limit, 0 not decided:
the one kind alive, or of two the one whose estimates spread less than 1/``spread_ratio``
of the other's (in units of their per-sample noise): a current fault's i_max stays put
while the operating point moves the V_bus a current limit would imply, and vice versa.
**[R]** every threshold here.
"""

from __future__ import annotations

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Out, Param, Rate, StateVar
from acsflow.blocks.detection import START
from acsflow.blocks.wheel import (
    TRIM_PARAMS,
    EMFTorqueLimiting,
    bus_current,
    bus_voltage_for_headroom,
    emf_headroom,
)

EMF_PARAMS = tuple(q for q in EMFTorqueLimiting.params if q.name != "v_valid_min")
"""The headroom law's constants, with EMFTorqueLimiting's defaults."""
HYPOTHESES = ("v_bus, drops on", "v_bus, drops off", "current limit")
"""Per hypothesis the state holds count, sum and sum of squares (3 each), then whether a
binding sample contradicted it (1 each)."""
N_STATE = 4 * len(HYPOTHESES)


@ops.kernel_function
def delivered_current(residual, command, kt, gd):
    """Current the wheel delivered (A): G_d·ū − r/k_t (``command`` ū in V, r in N·m)."""
    return gd * command - residual / kt


@ops.kernel_function
def counted(x, started, residual, command, speed, flag, kt, gd, k_f, r_b, r_in, p_q, ke,
            v_diode, bus_coeff, margin, min_speed, low_tolerance, i_max_nominal):
    """FaultIdentifier's state ``x`` with this sample counted: cleared while ``flag`` is
    down; a binding sample adds its estimate to every hypothesis it fits and marks the
    others contradicted. A sample at the nominal current clip (the EMF feedback braking
    a wheel into it) says nothing about V_bus."""
    new = x.copy()
    if not started:
        return new
    if flag < 0.5:
        new[:] = 0.0
        return new
    if abs(residual) / kt < margin or abs(speed) < min_speed:
        return new
    current = delivered_current(residual, command, kt, gd)
    emf = np.sign(residual) == np.sign(speed)
    v_h = -residual * np.sign(speed) / (kt * gd * k_f)
    high = bus_voltage_for_headroom(v_h, speed, current, True, r_b, r_in, p_q, ke, v_diode,
                                    bus_coeff)
    low = bus_voltage_for_headroom(v_h, speed, current, False, r_b, r_in, p_q, ke, v_diode,
                                   bus_coeff)
    values = (high, low, abs(current))
    fits = (emf and high > v_diode, emf and -low_tolerance <= low < v_diode,
            np.sign(residual) == np.sign(command) and abs(current) < abs(gd * command))
    at_clip = abs(current) >= i_max_nominal - margin
    for h in range(3):
        if h < 2 and at_clip:
            continue
        if fits[h]:
            new[3 * h] += 1.0
            new[3 * h + 1] += values[h]
            new[3 * h + 2] += values[h] * values[h]
        else:
            new[9 + h] = 1.0
    return new


@ops.kernel_function
def full_command_current(speed, v_bus, i_max, kt, gd, k_f, v_limit, r_b, r_in, p_q, ke,
                         v_diode, bus_coeff):
    """|I| (A) a wheel at ``speed`` (rad/s) delivers in steady state at the full command
    ±``v_limit`` that accelerates it, under ``v_bus`` (V) and ``i_max`` (A): the fixed point
    of MotorTorqueControl with EMFTorqueLimiting's feedback (50 iterations, from G_d·v_limit)."""
    s = 1.0 if speed >= 0.0 else -1.0
    current = ops.clip(gd * v_limit * s, -i_max, i_max)
    for _ in range(50):
        i_bus = bus_current(speed, current, v_bus, r_b, p_q, ke, v_diode, bus_coeff)
        v_h = emf_headroom(speed, i_bus, v_bus, r_in, ke, v_diode)
        v_emf = np.sign(speed) * k_f * min(v_h, 0.0)
        current = ops.clip(gd * (v_limit * s + v_emf), -i_max, i_max)
    return abs(current)


@ops.kernel_function
def mean_and_spread(n, total, squares, floor):
    """Mean and per-sample spread (at least ``floor``) of ``n`` >= 1 samples given their sum
    and sum of squares."""
    safe = max(n, 1.0)
    mean = total / safe
    return mean, np.sqrt(max(squares / safe - mean * mean, floor * floor))


class FaultIdentifier(Block):
    """Fault value from the physics residual.  I = G_d·ū − r/k_t; i_max = |I|, V_bus = h⁻¹(V_h)

    See the module docstring (fdi/observers/identification.py) for the two hypotheses,
    the binding test and the uncertainty.

    Ports
    -----
    residual : in, float64, shape (), unit N*m (physics residual τ − τ̂ of the sample)
    command : in, float64, shape (), unit V (6-s average of the ±5 V clipped command ū)
    speed : in, float64, shape (), unit rad/s (the sample's mean wheel speed ω̄)
    flag : in, float64, shape (), unit 1 (the detector's flag: estimates while it is up)
    v_bus : out, float64, shape (), unit V (identified bus voltage; nominal if unknown)
    v_bus_sigma : out, float64, shape (), unit V (its standard error; 0 if unknown)
    i_max : out, float64, shape (), unit A (identified current limit; nominal if unknown)
    i_max_sigma : out, float64, shape (), unit A (its standard error; 0 if unknown)
    identifiable : out, float64, shape (), unit 1 (1: ≥ min_samples binding samples)
    kind : out, float64, shape (), unit 1 (1 bus voltage, 2 current limit, 0 undecided)
    capability : out, float64, shape (), unit 1 (fraction of the healthy wheel's full-command
        current G_d·v_limit it still delivers at this speed under the identified fault, the
        lower of the two kinds while undecided; 0 for an identified bus below v_bus_min,
        0 while flagged and not identifiable, 1 while the flag is down:
        Reconfiguration's derating input)

    State
    -----
    sums : count, sum and sum of squares of each hypothesis's estimates since the flag
    rose; whether a binding sample contradicted each hypothesis.

    Parameters
    ----------
    kt, gd : the motor constants (MotorTorqueControl's)
    r_b, r_in, p_q, ke, k_f, v_diode, bus_coeff : the headroom law (EMFTorqueLimiting's)
    margin : float, default 0.02, unit A, > 0 (least current deficit of a binding sample) [R]
    min_speed : float, default 1.0, unit rad/s, >= 0 (slower samples are skipped) [R]
    min_samples : int, default 5, unit 1, >= 1 (binding samples before identifiable) [R]
    residual_sigma : float, default 1e-4, unit N*m, > 0 (per-sample residual noise,
        the uncertainty floor) [R]
    spread_ratio : float, default 3.0, unit 1, >= 1 (kind: the rival's relative spread) [R]
    low_tolerance : float, default 0.3, unit V, >= 0 (the below-diode V_bus branch fits
        a sample down to −low_tolerance: the residual noise) [R]
    v_bus_nominal, i_max_nominal : float, default 8.0 V and 1.0 A (outputs while unknown)
    v_limit : float, default 5.0, unit V, > 0 (the full command, MotorTorqueControl's)
    v_bus_min : float, default 1.6, unit V, >= 0 (an identified bus below it leaves the
        wheel no capability: a lost wheel goes out) [R]
    period_s : float, default 6.0, unit s, > 0 (sample period)
    start_s : float, default 0.0, unit s, >= 0 (samples before it are skipped)

    Rate
    ----
    Discrete, every period_s.

    Feedthrough
    -----------
    Every output depends on every input (the sample counts at once).

    Example
    -------
    ``identify: {type: FaultIdentifier, params: {start_s: 6.0}}`` fed by a physics detector's
    residual and flag, the clipped 6-s command and the 6-s mean speed.
    """

    inputs = (In("residual", (), "N*m"), In("command", (), "V"), In("speed", (), "rad/s"),
              In("flag", (), "1"))
    outputs = (Out("v_bus", (), "V"), Out("v_bus_sigma", (), "V"), Out("i_max", (), "A"),
               Out("i_max_sigma", (), "A"), Out("identifiable", (), "1"),
               Out("kind", (), "1"), Out("capability", (), "1"))
    params = (
        *(q for q in TRIM_PARAMS if q.name in ("kt", "gd")),
        *EMF_PARAMS,
        Param("margin", 0.02, unit="A", low=0.0, low_open=True, doc="binding current deficit"),
        Param("min_speed", 1.0, unit="rad/s", low=0.0, doc="slowest sample used"),
        Param("min_samples", 5, unit="1", kind="int", low=1.0, doc="samples to identify"),
        Param("residual_sigma", 1e-4, unit="N*m", low=0.0, low_open=True,
              doc="per-sample residual noise"),
        Param("spread_ratio", 3.0, unit="1", low=1.0, doc="kind: rival's relative spread"),
        Param("low_tolerance", 0.3, unit="V", low=0.0, doc="below-diode branch: least V_bus"),
        Param("v_bus_nominal", 8.0, unit="V", doc="output while unknown"),
        Param("i_max_nominal", 1.0, unit="A", doc="output while unknown"),
        Param("v_limit", 5.0, unit="V", low=0.0, low_open=True, doc="full command"),
        Param("v_bus_min", 1.6, unit="V", low=0.0, doc="capability 0 below it (no bus)"),
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
        START,
    )
    states = (StateVar("sums", size=N_STATE, initial=0.0),)
    rate = Rate.discrete("period_s")
    vectorized = False

    @staticmethod
    def output(t, x, u, p):
        s = counted(x, t >= p.start_s - 1e-9, u.residual, u.command, u.speed, u.flag, p.kt,
                    p.gd, p.k_f, p.r_b, p.r_in, p.p_q, p.ke, p.v_diode, p.bus_coeff, p.margin,
                    p.min_speed, p.low_tolerance, p.i_max_nominal)
        noise_i = p.residual_sigma / p.kt
        noise_v = p.residual_sigma / (p.kt * p.gd * p.k_f)
        hi, hi_spread = mean_and_spread(s[0], s[1], s[2], noise_v)
        lo, lo_spread = mean_and_spread(s[3], s[4], s[5], noise_v)
        cur, cur_spread = mean_and_spread(s[6], s[7], s[8], noise_i)
        hi_ok = s[9] < 0.5 and s[0] >= p.min_samples
        lo_ok = s[10] < 0.5 and s[3] >= p.min_samples
        cur_ok = s[11] < 0.5 and s[6] >= p.min_samples
        q_hi, q_lo, q_cur = hi_spread / noise_v, lo_spread / noise_v, cur_spread / noise_i
        # the bus-voltage estimate: the below-diode branch while it lives, unless the
        # drops-on one is steadier by spread_ratio (as steady: sigma widened to the gap)
        v, v_sig = p.v_bus_nominal, 0.0
        q_v = 0.0
        if hi_ok and (not lo_ok or q_lo > p.spread_ratio * q_hi):
            v, v_sig, q_v = hi, hi_spread / np.sqrt(s[0]), q_hi
        elif lo_ok:
            v, v_sig, q_v = lo, lo_spread / np.sqrt(s[3]), q_lo
            if hi_ok and q_hi <= p.spread_ratio * q_lo:
                v_sig = max(v_sig, abs(hi - lo))
        v_ok = hi_ok or lo_ok
        i, i_sig = p.i_max_nominal, 0.0
        if cur_ok:
            i, i_sig = cur, cur_spread / np.sqrt(s[6])
        kind = 0.0
        if v_ok and cur_ok:
            if q_cur > p.spread_ratio * q_v:
                kind = 1.0
            elif q_v > p.spread_ratio * q_cur:
                kind = 2.0
        elif v_ok:
            kind = 1.0
        elif cur_ok:
            kind = 2.0
        identifiable = 1.0 if v_ok or cur_ok else 0.0
        full = p.gd * p.v_limit
        capability = 1.0 if u.flag < 0.5 else 0.0
        if u.flag >= 0.5 and identifiable > 0.5:
            v_cap = p.v_bus_nominal if kind > 1.5 else v
            i_cap = p.i_max_nominal if kind > 0.5 and kind < 1.5 else i
            capability = 0.0 if v_cap < p.v_bus_min else full_command_current(
                u.speed, v_cap, i_cap, p.kt, p.gd, p.k_f, p.v_limit, p.r_b, p.r_in, p.p_q,
                p.ke, p.v_diode, p.bus_coeff) / full
        return v, v_sig, i, i_sig, identifiable, kind, capability

    @staticmethod
    def update(t, x, u, p, w):
        return counted(x, t >= p.start_s - 1e-9, u.residual, u.command, u.speed, u.flag,
                       p.kt, p.gd, p.k_f, p.r_b, p.r_in, p.p_q, p.ke, p.v_diode, p.bus_coeff,
                       p.margin, p.min_speed, p.low_tolerance, p.i_max_nominal)


BLOCKS = (FaultIdentifier,)
