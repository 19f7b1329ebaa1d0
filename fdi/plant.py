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


_MOTOR = {q.name: q.default for q in MotorTorqueControl.params}
_FRICTION = {q.name: q.default for q in BearingFriction.params}


def _friction_torque(omega0, temperature_c):
    """τ_v(T)·ω + τ_c (N·m) from the block defaults, τ_v(T) = (0.049 - 0.0002·(T + 30))·10⁻²
    (eq 2.21 as written)."""
    t = np.asarray(temperature_c, dtype=float)
    tau_v = (0.049 - 0.0002 * (t + 30.0)) * _FRICTION["viscous_factor"]
    return tau_v * np.asarray(omega0, dtype=float) + _FRICTION["tau_c"]


def friction_current_a(omega0, temperature_c=23.0):
    """The motor current (A) that holds the wheel at ``omega0`` (rad/s): friction / k_t;
    0.400 A at 25 rad/s and 23 °C."""
    return _friction_torque(omega0, temperature_c) / _MOTOR["kt"]


def friction_trim_v(omega0, temperature_c=23.0):
    """The command (V) that holds the wheel at ``omega0`` (rad/s): friction / (k_t·G_d);
    2.105 V at 25 rad/s and 23 °C."""
    return _friction_torque(omega0, temperature_c) / (_MOTOR["kt"] * _MOTOR["gd"])


def torque_per_volt() -> float:
    """k_t·G_d [N·m/V]: the healthy wheel's steady torque per volt of command above its
    trim (5.51e-3)."""
    return _MOTOR["kt"] * _MOTOR["gd"]
