"""The linear wheel model as a block: the rival residual generator inside a diagram.

reaction_wheel.md 1.2, eq 2.13 with the driver lag, no training: :func:`system` from the
wheel blocks' defaults, :func:`averaged` its 6-s averaged discrete form, the
LinearWheelObserver block running it on the referenced clipped command.
"""

from __future__ import annotations

import numpy as np

from acsflow.blocks._core import Block, In, Out, Param, Rate, StateVar
from acsflow.blocks.detection import START
from acsflow.blocks.wheel import BearingFriction, MotorTorqueControl, Rotor, viscous_coefficient


def _defaults(block) -> dict:
    return {p.name: p.default for p in block.params}


def system():
    """Continuous τ_z/u_r [N·m/V] of the linear wheel, block defaults at 23 degC.

    Driver lag G_d·ω_d/(s + ω_d) [A/V], k_t, rotor J·ω' = k_t·I_m − τ_v·ω, reaction torque
    τ_z = −(k_t·I_m − τ_v·ω). Its input, the referenced command
    u_r = u − (τ_v·ω + τ_c·sgn ω)/(G_d·k_t) [V], feeds the friction back at the measured
    speed, which cancels the rotor pole of eq 2.13:
    τ_z/u_r = −G_d·k_t·ω_d·J/(J·s + J·ω_d + τ_v), a 0.5 ms lag of DC gain −5.51e-3 N·m/V.
    A control.TransferFunction (python-control is imported here, not with the module).
    """
    import control

    m, j = _defaults(MotorTorqueControl), _defaults(Rotor)["wheel_inertia"]
    f = _defaults(BearingFriction)
    tv = viscous_coefficient(f["temperature_c"], f["viscous_factor"])
    a = [[-m["omega_d"], 0.0], [m["kt"] / j, -tv / j]]  # x = (I_m [A], ω [rad/s])
    wheel = control.ss(a, [[m["omega_d"] * m["gd"]], [0.0]],
                       [[-m["kt"], tv], [0.0, 1.0]], [[0.0], [0.0]])  # u -> (τ_z, ω)
    loop = control.feedback(wheel, np.array([[0.0, tv / (m["gd"] * m["kt"])]]), sign=1)
    return control.tf(loop[0, 0]).minreal()


def averaged(sample_s: float):
    """Discrete u_r[k] -> mean of τ_z over sample k (u_r held over it: exact for a ZOH
    input), period sample_s (a control.StateSpace)."""
    import control

    c = control.ss(system())
    n = c.nstates
    aug = control.ss(np.block([[c.A, np.zeros((n, 1))], [c.C, np.zeros((1, 1))]]),
                     np.vstack([c.B, c.D]), np.eye(n + 1), np.zeros((n + 1, 1)))
    d = control.c2d(aug, sample_s, "zoh")  # last state: ∫τ_z dt
    return control.ss(d.A[:n, :n], d.B[:n], d.A[n:, :n] / sample_s, d.B[n:] / sample_s,
                      sample_s)


def averaged_model(sample_s: float = 6.0) -> dict:
    """Parameters (a, b, c, d) of the LinearWheelObserver block for ``sample_s``."""
    d = averaged(sample_s)
    n = d.nstates
    return {"a": np.asarray(d.A, float).reshape(n * n).tolist(),
            "b": np.asarray(d.B, float).reshape(n).tolist(),
            "c": np.asarray(d.C, float).reshape(n).tolist(),
            "d": float(np.asarray(d.D).ravel()[0])}


DEFAULT_6S = {"a": [0.0], "b": [0.0004999875327784036], "c": [-0.0009183104352029993],
              "d": -0.005509403467449175}
"""averaged_model(6.0) at the wheel blocks' defaults, written out so that importing the
block library does not import python-control (1 s of every run's start-up);
tests/fdi/test_linear.py checks it against the computation."""


class LinearWheelObserver(Block):
    """Linear-wheel torque estimate.  x[k+1] = A·x[k] + B·u_r[k],  ŷ = C·x + D·u_r,  r = τ − ŷ

    The 6-s average of the linear wheel's reaction torque (eq 2.13 with the driver lag,
    the friction fed back at the measured speed: :func:`system`) for the referenced
    clipped command u_r held over each sample, from rest. Exact in steady speed and under
    a steady acceleration, approximate within a sample where the command varies fast
    (after a setpoint step) or the speed falls by tens of rad/s within a sample (the wheel
    coming off its 66.5-rad/s top speed at full braking torque leaves a residual of
    ~1e-3 N·m there). The default matrices
    are :data:`DEFAULT_6S`, the wheel blocks' defaults for a 6-s sample [R: one
    operating temperature, 23 degC]; ``averaged_model(period_s)`` gives them for another.

    Example
    -------
    ``residual: {type: LinearWheelObserver, params: {start_s: 6.0}}``
    """

    _default = DEFAULT_6S
    inputs = (In("command", (), "V", doc="referenced 6-s average of the clipped command u_r"),
              In("torque", (), "N*m", doc="6-s averaged measured reaction torque τ"))
    outputs = (Out("estimate", (), "N*m", depends_on=("command",), doc="ŷ"),
               Out("residual", (), "N*m", depends_on=("command", "torque"), doc="τ − ŷ"))
    params = (
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
        Param("a", _default["a"], kind="array", doc="state matrix A (n x n, row-major)"),
        Param("b", _default["b"], kind="array", doc="input matrix B (n)"),
        Param("c", _default["c"], kind="array", doc="output matrix C (n)"),
        Param("d", _default["d"], doc="feedthrough D"),
        START,
    )
    states = (StateVar("x", size=lambda p: np.size(p.b), initial=0.0,
                       doc="the discrete model's n states (zero: at rest)"),)
    rate = Rate.discrete("period_s")
    vectorized = False

    @classmethod
    def check_values(cls, values):
        n = np.size(values["b"])
        if np.size(values["a"]) != n * n or np.size(values["c"]) != n:
            return f"a must have {n}x{n} elements and c {n} (b has {n})"
        return None

    @staticmethod
    def output(t, x, u, p):
        if t < p.start_s - 1e-9:
            return 0.0, u.torque
        est = p.d * u.command
        for i in range(x.shape[0]):
            est += p.c[i] * x[i]
        return est, u.torque - est

    @staticmethod
    def update(t, x, u, p, w):
        new = x.copy()
        if t < p.start_s - 1e-9:
            return new
        n = x.shape[0]
        for i in range(n):
            acc = p.b[i] * u.command
            for j in range(n):
                acc += p.a[i * n + j] * x[j]
            new[i] = acc
        return new


BLOCKS = (LinearWheelObserver,)
