"""Fault-decision blocks of the thesis's FDI scheme (section 3.3.3-3.3.4): MovingAverage,
ThresholdComparator, PersistenceDecision. All discrete at the observer's sample period."""

from __future__ import annotations

import numpy as np

from acsflow.blocks._core import Block, In, Out, Param, Rate

NEVER = -1.0
"""Stored in time states that have no value yet (times are >= 0)."""


class MovingAverage(Block):
    """Mean of the last ``window`` samples.  y[k] = (1/m)·Σ_{j=k-m+1..k} u[j],  m = min(k+1, window)

    The thesis filters the residual over 250 samples (25 min) for recall thresholds and
    305 for training thresholds (section 3.3.3). Until ``window`` samples exist, the mean is
    over those seen so far.

    Ports
    -----
    u : in, float64 scalar, any unit
    y : out, float64 scalar, unit of u

    State
    -----
    ring buffer of the last ``window`` inputs, then the count of samples seen (capped at
    ``window``) and the position of the next write.

    Parameters
    ----------
    window : int >= 1, default 250, samples
    period_s : float > 0, default 6.0, s (the sample period; 0.1 min in the thesis)

    Rate
    ----
    Discrete, every ``period_s``.

    Feedthrough
    -----------
    y depends on u (the current sample is part of the mean).

    Example
    -------
    ``ma: {type: MovingAverage, params: {window: 250, period_s: 6.0}}``
    """

    inputs = (In("u"),)
    outputs = (Out("y", unit="like:u", depends_on=("u",)),)
    params = (
        Param("window", 250, unit="samples", kind="int", low=1, high=100_000,
              doc="samples averaged"),
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
    )
    rate = Rate.discrete("period_s")

    @classmethod
    def state_size(cls, values) -> int:
        return int(values["window"]) + 2

    @classmethod
    def initial_state(cls, values, batch) -> np.ndarray:
        return np.zeros((batch, int(values["window"][0]) + 2))

    @staticmethod
    def output(t, x, u, p):
        n = x.shape[1] - 2
        y = np.empty(x.shape[0])
        for b in range(x.shape[0]):
            count = int(x[b, n])
            pos = int(x[b, n + 1])
            total = u.u[b]
            for j in range(count):
                if count < n or j != pos:  # the oldest sample leaves when the buffer is full
                    total += x[b, j]
            y[b] = total / min(count + 1, n)
        return (y,)

    @staticmethod
    def update(t, x, u, p, w):
        n = x.shape[1] - 2
        new = x.copy()
        for b in range(x.shape[0]):
            pos = int(x[b, n + 1])
            new[b, pos] = u.u[b]
            new[b, n] = min(x[b, n] + 1.0, n)
            new[b, n + 1] = (pos + 1) % n
        return new


class ThresholdComparator(Block):
    """Is the residual outside its band?  out = [r > U(τ)] or [r < L(τ)],  τ = t - t_change

    The thresholds are curves of the time since the last setpoint change (thesis section
    3.3.3: mean ± α·σ of fault-free residuals), interpolated linearly in ``times_min`` and
    held at their last values. A setpoint change is seen as any change of the input
    ``setpoint`` between samples; before the first change, τ counts from t = 0.

    Ports
    -----
    residual : in, float64 scalar, N*m (the filtered residual)
    setpoint : in, float64 scalar, rad
    outside : out, float64 scalar (1.0 outside the band, else 0.0)
    upper : out, float64 scalar, N*m (the upper threshold now)
    lower : out, float64 scalar, N*m (the lower threshold now)

    State
    -----
    time of the last setpoint change [s], the setpoint seen last [rad].

    Parameters
    ----------
    times_min : array, min (time since the setpoint change of each curve point, increasing)
    upper : array, N*m (upper threshold at each point)
    lower : array, N*m (lower threshold at each point)
    period_s : float > 0, default 6.0, s

    Rate
    ----
    Discrete, every ``period_s``.

    Feedthrough
    -----------
    outside, upper and lower depend on residual and setpoint.

    Example
    -------
    ``band: {type: ThresholdComparator, params: {times_min: [0, 60], upper: [1.0e-3, 1.0e-4], lower: [-1.0e-3, -1.0e-4]}}``
    """

    inputs = (In("residual", unit="N*m"), In("setpoint", unit="rad"))
    outputs = (
        Out("outside", unit="1"),
        Out("upper", unit="N*m"),
        Out("lower", unit="N*m"),
    )
    params = (
        Param("times_min", [0.0], unit="min", kind="array", low=0.0, doc="curve abscissae"),
        Param("upper", [1.0], unit="N*m", kind="array", doc="upper threshold curve"),
        Param("lower", [-1.0], unit="N*m", kind="array", doc="lower threshold curve"),
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
    )
    rate = Rate.discrete("period_s")

    @classmethod
    def check_values(cls, values):
        times = np.atleast_1d(np.asarray(values["times_min"], float))
        up = np.atleast_1d(np.asarray(values["upper"], float))
        lo = np.atleast_1d(np.asarray(values["lower"], float))
        if times.ndim != 1 or up.shape != times.shape or lo.shape != times.shape:
            return "times_min, upper and lower must be lists of the same length"
        if np.any(np.diff(times) <= 0):
            return "times_min must be strictly increasing"
        if np.any(lo > up):
            return "lower must not exceed upper"
        return None

    @classmethod
    def state_size(cls, values) -> int:
        return 2

    @classmethod
    def initial_state(cls, values, batch) -> np.ndarray:
        return np.zeros((batch, 2))

    @staticmethod
    def output(t, x, u, p):
        batch = x.shape[0]
        outside = np.empty(batch)
        upper = np.empty(batch)
        lower = np.empty(batch)
        for b in range(batch):
            changed = x[b, 1] != u.setpoint[b] and t > 0.0
            since = 0.0 if changed else (t - x[b, 0]) / 60.0
            times = p.times_min[b].ravel()
            upper[b] = np.interp(since, times, p.upper[b].ravel())
            lower[b] = np.interp(since, times, p.lower[b].ravel())
            r = u.residual[b]
            outside[b] = 1.0 if (r > upper[b] or r < lower[b]) else 0.0
        return outside, upper, lower

    @staticmethod
    def update(t, x, u, p, w):
        new = x.copy()
        for b in range(x.shape[0]):
            if x[b, 1] != u.setpoint[b] and t > 0.0:
                new[b, 0] = t
            new[b, 1] = u.setpoint[b]
        return new


class PersistenceDecision(Block):
    """Fault flag after a long enough excursion.  flag = [outside for ≥ persist_min]

    Thesis section 3.3.4: a fault is declared when the filtered residual stays outside
    its band continuously for 20 minutes; shorter excursions are not false alarms. The flag
    is not latched: it drops when the residual returns inside the band (a fault removed).

    Ports
    -----
    outside : in, float64 scalar (1.0 outside the band)
    flag : out, float64 scalar (1.0 while a fault is declared)
    onset_min : out, float64 scalar, min (start of the current excursion; -1 when inside)

    State
    -----
    start time of the current excursion [s] (-1 when inside the band).

    Parameters
    ----------
    persist_min : float > 0, default 20.0, min
    period_s : float > 0, default 6.0, s

    Rate
    ----
    Discrete, every ``period_s``.

    Feedthrough
    -----------
    flag and onset_min depend on outside.

    Example
    -------
    ``decision: {type: PersistenceDecision, params: {persist_min: 20.0}}``
    """

    inputs = (In("outside", unit="1"),)
    outputs = (Out("flag", unit="1"), Out("onset_min", unit="min"))
    params = (
        Param("persist_min", 20.0, unit="min", low=0.0, low_open=True,
              doc="required excursion length"),
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
    )
    rate = Rate.discrete("period_s")

    @classmethod
    def state_size(cls, values) -> int:
        return 1

    @classmethod
    def initial_state(cls, values, batch) -> np.ndarray:
        return np.full((batch, 1), NEVER)

    @staticmethod
    def output(t, x, u, p):
        out = u.outside > 0.5
        start = np.where(out, np.where(x[:, 0] < 0.0, t, x[:, 0]), NEVER)
        # Declared at (first sample outside) + persist_min, if still outside then.
        lasted = np.where(out, t - start, 0.0)
        flag = np.where(lasted >= p.persist_min * 60.0 - 1e-9, 1.0, 0.0)
        return flag, np.where(out, start / 60.0, NEVER)

    @staticmethod
    def update(t, x, u, p, w):
        out = u.outside > 0.5
        return np.where(out, np.where(x[:, 0] < 0.0, t, x[:, 0]), NEVER).reshape(-1, 1)


BLOCKS = (MovingAverage, ThresholdComparator, PersistenceDecision)
