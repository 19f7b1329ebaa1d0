"""The trim-referenced command as a block: the input of a ``referenced`` ATDNN observer."""

from __future__ import annotations

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Out, Param, Rate, StateVar
from acsflow.blocks.detection import START
from acsflow.blocks.wheel import TRIM_PARAMS, friction_trim


class TrimReference(Block):
    """Command minus the friction trim.  u_ref = u − (τ_v(T)·ω + τ_c·sgn ω)/(k_t·G_d)

    The trim is the command that holds a healthy wheel at speed ω: its friction torque
    (BearingFriction, eq 2.21 with the thesis's 10⁻² factor) over the motor's torque per
    volt k_t·G_d (MotorTorqueControl). fdi/observers/inputs.py explains why an observer reads this
    instead of the raw command. The defaults are the wheel blocks'; T is the telemetered
    bearing temperature (a parameter here).

    Example
    -------
    ``reference: {type: TrimReference, params: {temperature_c: 23.0}}``
    """

    inputs = (
        In("command", (), "V", doc="torque command voltage u"),
        In("speed", (), "rad/s",
           doc="wheel speed ω averaged over the command's sample interval, e.g. Integrator + "
               "DiscreteDerivative like the command; offline, fdi/observers/inputs.py "
               "interval_mean of the sampled speeds"),
    )
    outputs = (Out("referenced", (), "V", depends_on=("command", "speed"),
                   doc="u_ref, the command minus the friction trim"),)
    params = TRIM_PARAMS
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        return (u.command - friction_trim(u.speed, p.temperature_c, p.tau_c, p.viscous_factor,
                                          p.kt, p.gd),)


SAMPLED = (Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"), START)
"""The parameters of a block on the 6-s FDI samples: their period and the first one."""


class IntervalMean(Block):
    """Mean of a sampled signal over each sample interval.  y[k] = (u[k] + u[k−1])/2

    The trapezoid of the signal's samples at the interval's two ends (fdi/observers/inputs.py
    interval_mean, what the observers were trained on): the wheel speed over the same 6 s
    as the averaged command. The first sample (at ``start_s``) has no interval before it:
    y = u there.

    Example
    -------
    ``speed_mean: {type: IntervalMean, params: {period_s: 6.0, start_s: 6.0}}``
    """

    inputs = (In("u"),)
    outputs = (Out("y", unit="like:u", depends_on=("u",)),)
    params = SAMPLED
    states = (StateVar("previous", "like:u", doc="the previous sample of u"),)
    rate = Rate.discrete("period_s")

    @staticmethod
    def output(t, x, u, p):
        first = t < p.start_s + 1e-9
        return (ops.where(first, u.u, 0.5 * (u.u + x[0])),)

    @staticmethod
    def update(t, x, u, p, w):
        return (u.u,)


class MovingMedian(Block):
    """Median of the last 5 samples.  y[k] = median(u[k−4], ..., u[k]) (of those seen)

    A spike-proof prefilter of a residual [R: 5 samples = 30 s at 6 s]: one outlying
    sample moves a mean by a fifth of its size and the median not at all. Until 5 samples
    exist, the median is over those seen (from ``start_s``; y = u before it).

    Example
    -------
    ``median: {type: MovingMedian, params: {period_s: 6.0, start_s: 6.0}}``
    """

    inputs = (In("u"),)
    outputs = (Out("y", unit="like:u", depends_on=("u",)),)
    params = SAMPLED
    states = (StateVar("last", "like:u", size=4, doc="the last 4 samples, newest first"),
              StateVar("seen", doc="how many were seen (at most 4)"))
    rate = Rate.discrete("period_s")
    vectorized = False  # sorts a window per scenario

    @staticmethod
    def output(t, x, u, p):
        if t < p.start_s - 1e-9:
            return (u.u,)
        n = int(x[4]) + 1
        window = np.empty(n)
        window[0] = u.u
        window[1:] = x[:n - 1]
        return (np.median(window),)

    @staticmethod
    def update(t, x, u, p, w):
        new = x.copy()
        if t < p.start_s - 1e-9:
            return new
        new[1:4] = x[0:3]
        new[0] = u.u
        new[4] = min(x[4] + 1.0, 4.0)
        return new


BLOCKS = (TrimReference, IntervalMean, MovingMedian)
