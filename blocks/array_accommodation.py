"""Accommodation before the declaration: a short wheel's deficit delivered by the others.

A wheel whose motor current falls short of its command (a current limit or a bus-voltage
fault that binds) stops giving the body the torque the allocation asked of it; until a
detector declares it, the attitude error it causes is left to the PIDs. ShortfallCompensation
reads every wheel's own telemetry each control step and has the other wheels deliver what a
short wheel did not, each of them correcting its own friction change as its speed moves
(docs/recovery.md, "Accommodation before the declaration").
"""

from __future__ import annotations

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, ColsOf, In, Out, Param, Rate, StateVar
from acsflow.blocks.array import axes_param, per_wheel_problem
from acsflow.blocks.array_allocation import allocation_matrix
from acsflow.blocks.wheel import friction_trim

TELEMETRY = ("current", "torque", "trim", "weight", "speed")
"""The inputs the outputs read (not ``command``: it is stored for the next step)."""


def _wheels(p) -> int:
    """N, the number of wheels (columns of the spin-axis matrix)."""
    return p.axes.shape[1]


@ops.kernel_function
def shortfall_command(g, previous, current, torque, trim, weight, speed, temperature_c, tau_c,
                      viscous_factor, gd, kt, shortfall_min):
    """The accommodation's wheel commands (N,) in V and the short mask (N,)
    (ShortfallCompensation: each wheel that follows its command corrects its own friction
    change off its trim speed, a short wheel's deficit goes to the others)."""
    n = g.shape[1]
    short = np.zeros(n)
    carrier = np.zeros(n)
    missing = np.zeros(3)
    out = np.zeros(n)
    for i in range(n):
        if abs(previous[i] - current[i] / gd) > shortfall_min:
            short[i] = 1.0
            deficit = previous[i] - trim[i] + torque[i] / (kt * gd)
            for j in range(3):
                missing[j] = missing[j] + g[j, i] * deficit
        else:
            out[i] = friction_trim(speed[i], temperature_c[i], tau_c, viscous_factor, kt,
                                   gd) - trim[i]
            if weight[i] > 0.0:
                carrier[i] = weight[i]
    if short.sum() == 0.0:
        return out, short
    a = allocation_matrix(g, carrier)
    for i in range(n):
        acc = 0.0
        for j in range(3):
            acc = acc + a[i, j] * missing[j]
        out[i] = out[i] + acc
    return out, short


class ShortfallCompensation(Block):
    """Every wheel gives the body the allocation's model torque.  c_i = Δt_i (following)
    + (A_c·Σ_short g_k·s_k)_i

    The allocation (TorqueAllocation) models wheel i's reaction torque as −k_t·G_d·(v_i −
    t_i), t_i its friction trim at its initial speed. Each control step, from each wheel's
    own telemetry — the command it was given in the last step v_i (clipped to ±v_limit,
    the block's state), its motor current I_i, its reaction torque τ_i about its spin axis
    and its speed Ω_i — a wheel is **short** when its current misses its command,
    |v_i − I_i/G_d| > ``shortfall_min`` (a healthy driver follows within 1e-8 V: its
    current lag is e^(−ω_d·dt) = 2e-9 of a step; a current limit or a bus fault that binds
    is short), else **following**:

    * a following wheel corrects its own friction change off its trim speed: Δt_i =
      τ_f(Ω_i, T_i)/(k_t·G_d) − t_i (eq 2.21, blocks.wheel.friction_trim), so it gives the
      model torque at any speed (when it takes a short wheel's momentum and runs from 25
      to 45 rad/s, its friction grows by 0.008 N·m: the size of the fault it takes over);
    * a short wheel's deficit, in volts of command, is what the model asked of it minus
      what it gave, s_k = (v_k − t_k) + τ_k/(k_t·G_d); it includes the friction it sheds
      while it runs down, and is 0 again once a wheel that is out (v_k = t_k) has run down
      (τ_k = 0). The body demand Σ_short g_k·s_k goes to the following wheels in use
      (weight > 0) by the weighted minimum-norm allocation A_c over them
      (``allocation_matrix``); a short wheel gets nothing itself, so nothing circulates;
      with fewer than three independent carriers the pseudo-inverse drops the direction
      they cannot torque.

    Added to the allocation's command, the body gets what the allocation asked for, one
    step (``period_s``) late, whatever the detectors have declared: the attitude error a
    short wheel causes before its declaration is gone, not waited for. ``enabled: false``
    (recovery off) outputs 0.

    **[R]** The control loop reads each wheel's motor current, reaction torque (the
    tachometer's J·ΔΩ/Δt) and speed every control step, as it sends the command, and knows
    the friction law and each bearing's temperature (as the FDI observers do). **[R]**
    shortfall_min = 0.05 V (9.5 mA, 0.28 mN·m): far above a healthy driver's 1e-8 V, half
    the identification's 0.02-A binding margin. G_d, k_t, τ_c, the viscous factor: the
    wheel's (MotorTorqueControl, BearingFriction).

    Example
    -------
    ``accommodation: {type: ShortfallCompensation, params: {period_s: 0.01}}``
    """

    inputs = (
        In("command", ColsOf("axes"), "V", doc="this step's wheel commands (stored)"),
        In("current", ColsOf("axes"), "A", doc="motor currents"),
        In("torque", ColsOf("axes"), "N*m", doc="reaction torques about the spin axes"),
        In("trim", ColsOf("axes"), "V", doc="friction trims"),
        In("weight", ColsOf("axes"), "1", doc="allocation weights"),
        In("speed", ColsOf("axes"), "rad/s", doc="wheel speeds"),
    )
    outputs = (
        Out("command", ColsOf("axes"), "V", depends_on=TELEMETRY, doc="added wheel commands"),
        Out("short", ColsOf("axes"), "1", depends_on=TELEMETRY,
            doc="1 while a wheel's current misses its command"),
    )
    params = (
        axes_param(),
        Param("enabled", True, unit="1", kind="bool", doc="accommodation on"),
        Param("temperature_c", [23.0, 23.0, 23.0], unit="degC", kind="array",
              doc="bearing temperature per wheel"),
        Param("tau_c", 0.002, unit="N*m", low=0.0, doc="Coulomb friction"),
        Param("viscous_factor", 0.01, unit="1", low=0.0, doc="10^-2 factor of eq 2.21"),
        Param("gd", 0.19, unit="A/V", low=0.0, low_open=True, doc="driver gain G_d"),
        Param("kt", 0.029, unit="N*m/A", low=0.0, low_open=True, doc="torque constant k_t"),
        Param("v_limit", 5.0, unit="V", low=0.0, low_open=True, doc="command range +-v_limit"),
        Param("shortfall_min", 0.05, unit="V", low=0.0, doc="short above it [R]"),
        Param("period_s", 0.01, unit="s", low=0.0, low_open=True, doc="control step"),
    )
    states = (StateVar("previous", "V", size=_wheels,
                       doc="per wheel, the last step's command clipped to +-v_limit"),)
    rate = Rate.discrete("period_s")
    vectorized = False  # per-wheel branches and matrix algebra, one scenario per call

    @classmethod
    def check_values(cls, values):
        return per_wheel_problem(values, "temperature_c")

    @staticmethod
    def output(t, x, u, p):
        n = p.axes.shape[1]
        if p.enabled < 0.5:
            return (np.zeros(n), np.zeros(n))
        command, short = shortfall_command(p.axes, x, u.current, u.torque, u.trim, u.weight,
                                           u.speed, p.temperature_c, p.tau_c,
                                           p.viscous_factor, p.gd, p.kt, p.shortfall_min)
        return (command, short)

    @staticmethod
    def update(t, x, u, p, w):
        return ops.clip(u.command, -p.v_limit, p.v_limit)


BLOCKS = (ShortfallCompensation,)
"""The accommodation block, for the registry."""
