"""The linear wheel model as a block: the rival residual generator inside a diagram."""

from __future__ import annotations

import numpy as np

from acsflow.blocks._core import Block, In, Out, Param, Rate, StateVar
from acsflow.blocks.detection import START


def averaged_model(sample_s: float = 6.0) -> dict:
    """Parameters (a, b, c, d) of the 6-s averaged linear wheel (fdi/rivals.py
    LinearObserver.averaged, from the wheel blocks' defaults), for ``sample_s``."""
    from acsflow.fdi.rivals import LinearObserver

    d = LinearObserver().averaged(sample_s)
    n = d.nstates
    return {"a": np.asarray(d.A, float).reshape(n * n).tolist(),
            "b": np.asarray(d.B, float).reshape(n).tolist(),
            "c": np.asarray(d.C, float).reshape(n).tolist(),
            "d": float(np.asarray(d.D).ravel()[0])}


class LinearWheelObserver(Block):
    """Linear-wheel torque estimate.  x[k+1] = A·x[k] + B·u_r[k],  ŷ = C·x + D·u_r,  r = τ − ŷ

    The 6-s average of the linear wheel's reaction torque (eq 2.13 with the driver lag,
    the friction fed back at the measured speed: fdi/rivals.py LinearObserver) for the
    referenced clipped command u_r held over each sample, from rest. The default matrices
    are computed at import from the wheel blocks' defaults for a 6-s sample [R: one
    operating temperature, 23 degC]; ``averaged_model(period_s)`` gives them for another.

    Ports
    -----
    command : in, float64, shape (), unit V (referenced 6-s average of the clipped command)
    torque : in, float64, shape (), unit N*m (6-s averaged measured reaction torque)
    estimate : out, float64, shape (), unit N*m (ŷ)
    residual : out, float64, shape (), unit N*m (τ − ŷ)

    State
    -----
    x : the discrete model's n states (zero: at rest).

    Parameters
    ----------
    period_s : float, default 6.0, unit s, > 0 (sample period)
    a : array, unit 1 (n x n, row-major), b, c : array (n), d : float (the model)
    start_s : float, default 0.0, unit s, >= 0 (samples before it are skipped)

    Rate
    ----
    Discrete, every period_s.

    Feedthrough
    -----------
    estimate depends on command; residual on command and torque.

    Example
    -------
    ``residual: {type: LinearWheelObserver, params: {start_s: 6.0}}``
    """

    _default = averaged_model(6.0)
    inputs = (In("command", (), "V"), In("torque", (), "N*m"))
    outputs = (Out("estimate", (), "N*m", depends_on=("command",)),
               Out("residual", (), "N*m", depends_on=("command", "torque")))
    params = (
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
        Param("a", _default["a"], kind="array", doc="state matrix, row-major"),
        Param("b", _default["b"], kind="array", doc="input matrix"),
        Param("c", _default["c"], kind="array", doc="output matrix"),
        Param("d", _default["d"], doc="feedthrough"),
        START,
    )
    states = (StateVar("x", size="param:b", initial=0.0),)
    rate = Rate.discrete("period_s")
    vectorized = False

    @classmethod
    def check_values(cls, values):
        n = np.size(values["b"])
        if np.size(values["a"]) != n * n or np.size(values["c"]) != n:
            return f"a must have {n}x{n} elements and c {n} (b has {n})"
        return None

    @classmethod
    def initial_state(cls, values, batch):
        return np.zeros((batch, int(np.size(values["b"][0]))))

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
