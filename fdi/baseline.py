"""The trivial baseline detector (a rival of the ATDNN, FDI issue 7b): command minus trim.

In closed loop a compensable wheel fault leaves the steady reaction torque unchanged and
shifts the torque command voltage instead (reaction_wheel.md 1.7): the PID integrator adds
what the fault takes away. The baseline residual is the 6-s averaged command minus the
command a healthy wheel needs at its measured speed, the friction trim
(τ_v·ω + τ_c·sgn ω)/(k_t·G_d). Filtered over 25 min it reads the fault directly.
"""

from __future__ import annotations

import numpy as np

from acsflow.fdi.plant import friction_trim_v


def residual(command: np.ndarray, wheel_speed: np.ndarray, temperature_c: float = 23.0):
    """Baseline residual (V): command_avg - trim(ω), elementwise over (B, T) records."""
    speed = np.asarray(wheel_speed, dtype=float)
    trim = np.sign(speed) * friction_trim_v(np.abs(speed), temperature_c)
    return np.asarray(command, dtype=float) - trim
