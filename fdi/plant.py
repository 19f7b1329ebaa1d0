"""What the FDI layer needs to know about the plant: axes, PID gains, the friction trim."""

from __future__ import annotations

import numpy as np

from acsflow.blocks.wheel import BearingFriction, MotorTorqueControl

AXES = {"roll": 17.0, "pitch": 15.0, "yaw": 22.0}
"""Body inertia per axis, kg·m² (thesis Table 2.3)."""

KD_PER_INERTIA = -60.0
"""PID gain K_d = -60·I V·s/rad (acsflow design-pid), with z1 = 0.2, z2 = 0.002 1/s."""


def kd(axis: str) -> float:
    return KD_PER_INERTIA * AXES[axis]


def friction_trim_v(omega0, temperature_c=23.0):
    """The command (V) that holds the wheel at ``omega0`` (rad/s): friction / (k_t·G_d).

    From the block defaults: τ_v(T) = (0.049 - 0.0002·(T + 30))·10⁻² (eq 2.21 as written)
    and τ_c; 2.105 V at 25 rad/s and 23 °C.
    """
    friction = {q.name: q.default for q in BearingFriction.params}
    motor = {q.name: q.default for q in MotorTorqueControl.params}
    t = np.asarray(temperature_c, dtype=float)
    tau_v = (0.049 - 0.0002 * (t + 30.0)) * friction["viscous_factor"]
    torque = tau_v * np.asarray(omega0, dtype=float) + friction["tau_c"]
    return torque / (motor["kt"] * motor["gd"])
