"""The linear wheel model as a rival residual generator, with the interface of
study.Observer: :class:`LinearObserver` (reaction_wheel.md 1.2, eq 2.13 with the driver
lag), no training. The torch GRU rival is fdi/gru.py.

It reads the referenced command (fdi/inputs.py) and returns measured − estimated 6-s
averaged reaction torque [N·m], (B, T).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy.signal import lfilter

from acsflow.blocks.wheel import BearingFriction, MotorTorqueControl, Rotor, viscous_coefficient
from acsflow.fdi import inputs
from acsflow.fdi.study import sweep_residual


def _defaults(block) -> dict:
    return {p.name: p.default for p in block.params}


def _referenced(command, speed, temperature_c) -> np.ndarray:
    """Referenced command (B, T) [V] from sampled speeds (fdi/inputs.py)."""
    return inputs.exo("referenced", command, speed, temperature_c)[..., 0]


@dataclass(frozen=True)
class LinearObserver:
    """Linear wheel: driver lag G_d·ω_d/(s + ω_d) [A/V], k_t, rotor J·ω' = k_t·I_m − τ_v·ω,
    reaction torque τ_z = −(k_t·I_m − τ_v·ω) [N·m] (eq 2.13 with the lag), block defaults
    at 23 degC. Its input, the referenced command u_r = u − (τ_v·ω + τ_c·sgn ω)/(G_d·k_t) [V],
    feeds the friction back at the measured speed, which cancels the rotor pole of eq 2.13:
    τ_z/u_r = −G_d·k_t·ω_d·J/(J·s + J·ω_d + τ_v), a 0.5 ms lag of DC gain −5.51e-3 N·m/V.

    The 6-s average of the output is exact for u_r held over each sample (ZOH). The data's
    u_r is the 6-s average of the command clipped to ±v_limit (``clipped_avg`` of axis.yaml
    and acs.yaml) minus the trim at the sample's mean speed (fdi/inputs.py): exact in
    steady speed and under a steady acceleration, approximate within a sample where the
    command varies fast (after a setpoint step) or the speed falls by tens of rad/s within
    a sample (the wheel coming off its 66.5-rad/s top speed at full braking torque leaves
    a residual of ~1e-3 N·m there).
    """

    name: str = "linear"

    def system(self) -> control.TransferFunction:
        """Continuous τ_z/u_r [N·m/V] from the wheel's state space and the referencing loop."""
        m, j = _defaults(MotorTorqueControl), _defaults(Rotor)["wheel_inertia"]
        f = _defaults(BearingFriction)
        tv = viscous_coefficient(f["temperature_c"], f["viscous_factor"])
        a = [[-m["omega_d"], 0.0], [m["kt"] / j, -tv / j]]  # x = (I_m [A], ω [rad/s])
        wheel = control.ss(a, [[m["omega_d"] * m["gd"]], [0.0]],
                           [[-m["kt"], tv], [0.0, 1.0]], [[0.0], [0.0]])  # u -> (τ_z, ω)
        loop = control.feedback(wheel, np.array([[0.0, tv / (m["gd"] * m["kt"])]]), sign=1)
        return control.tf(loop[0, 0]).minreal()

    def averaged(self, sample_s: float) -> control.StateSpace:
        """Discrete u_r[k] -> mean of τ_z over sample k (u_r held over it), period sample_s."""
        c = control.ss(self.system())
        n = c.nstates
        aug = control.ss(np.block([[c.A, np.zeros((n, 1))], [c.C, np.zeros((1, 1))]]),
                         np.vstack([c.B, c.D]), np.eye(n + 1), np.zeros((n + 1, 1)))
        d = control.c2d(aug, sample_s, "zoh")  # last state: ∫τ_z dt
        return control.ss(d.A[:n, :n], d.B[:n], d.A[n:, :n] / sample_s, d.B[n:] / sample_s,
                          sample_s)

    def estimate(self, referenced, sample_s: float) -> np.ndarray:
        """(B, T) 6-s averaged τ_z [N·m] from u_r (B, T) [V], at rest (u_r = 0) before."""
        tf = control.tf(self.averaged(sample_s))
        num, den = (np.asarray(v[0][0], float) for v in (tf.num, tf.den))
        return lfilter(num, den, np.asarray(referenced, float), axis=-1)

    def residual(self, sw, prefix: str = "axis/") -> np.ndarray:
        return sweep_residual(self, sw, prefix)

    def residual_of(self, command, torque, speed, temperature_c=23.0,
                    sample_s: float = 6.0, clipped=None) -> np.ndarray:
        """Measured − estimated torque [N·m] from (B, T) records (study.Observer's form).
        ``clipped``: the 6-s average of the command as the wheel's ±v_limit clip passes it;
        without it, the average clipped instead (wrong where the command crosses the clip
        within a sample)."""
        if clipped is None:
            limit = _defaults(MotorTorqueControl)["v_limit"]
            clipped = np.clip(command, -limit, limit)
        return torque - self.estimate(_referenced(clipped, speed, temperature_c), sample_s)
