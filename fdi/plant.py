"""What the FDI layer needs to know about the plant: axes, PID gains, the friction trim."""

from __future__ import annotations

import numpy as np

from acsflow.blocks.wheel import (
    BearingFriction,
    MotorTorqueControl,
    friction_torque,
    friction_trim,
)

AXES = ("roll", "pitch", "yaw")
"""The axes, in the order of every 3-vector of the three-axis diagrams (x, y, z)."""

INERTIA = {"roll": 17.0, "pitch": 15.0, "yaw": 22.0}
"""Body inertia per axis, kg·m² (thesis Table 2.3)."""

KD_PER_INERTIA = -60.0
"""PID gain K_d = -60·I V·s/rad (acsflow design-pid), with z1 = 0.2, z2 = 0.002 1/s."""


def kd(axis: str) -> float:
    return KD_PER_INERTIA * INERTIA[axis]


_MOTOR = {q.name: q.default for q in MotorTorqueControl.params}
_FRICTION = {q.name: q.default for q in BearingFriction.params}


def _friction_torque(omega0, temperature_c):
    """Eq 2.21 (N·m) at ``omega0`` (rad/s) and ``temperature_c`` (°C), block defaults."""
    return friction_torque(np.asarray(omega0, dtype=float), np.asarray(temperature_c, dtype=float),
                           _FRICTION["tau_c"], _FRICTION["viscous_factor"])


def friction_current_a(omega0, temperature_c=23.0):
    """The motor current (A) that holds the wheel at ``omega0`` (rad/s): friction / k_t;
    0.400 A at 25 rad/s and 23 °C."""
    return _friction_torque(omega0, temperature_c) / _MOTOR["kt"]


def friction_trim_v(omega0, temperature_c=23.0):
    """The command (V) that holds the wheel at ``omega0`` (rad/s): friction / (k_t·G_d);
    2.105 V at 25 rad/s and 23 °C."""
    return friction_trim(np.asarray(omega0, dtype=float), np.asarray(temperature_c, dtype=float),
                         _FRICTION["tau_c"], _FRICTION["viscous_factor"], _MOTOR["kt"],
                         _MOTOR["gd"])


def torque_per_volt() -> float:
    """k_t·G_d [N·m/V]: the healthy wheel's steady torque per volt of command above its
    trim (5.51e-3)."""
    return _MOTOR["kt"] * _MOTOR["gd"]
