"""Fault-decision blocks of the thesis's FDI scheme (section 3.3.3-3.3.4): MovingAverage,
ThresholdComparator, PersistenceDecision. All discrete at the observer's sample period."""

from __future__ import annotations

import json
import os
import zipfile

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, FileParam, In, Out, Param, Rate, StateVar

NEVER = -1.0
"""Stored in time states that have no value yet (times are >= 0)."""

THRESHOLD_FORMAT = 1
"""Version of the threshold-curve file (fdi/decision/thresholds.py Thresholds.save)."""

START = Param("start_s", 0.0, unit="s", low=0.0,
              doc="first sample that counts (earlier hits are skipped)")
"""Samples before ``start_s`` are skipped: the 6-s averages have no complete interval at
t = 0, so the FDI chain starts at t = sample_s (diagrams/fdi/)."""


def band(mean, std, std_floor, alpha):
    """A threshold curve: mean + α·max(std, std_floor) [N·m] (section 3.3.3)."""
    return mean + alpha * np.maximum(std, std_floor)


@ops.kernel_function
def outside_band(r, upper, lower):
    """1.0 where the residual ``r`` is outside [lower, upper], else 0.0 (elementwise)."""
    return ops.where((r > upper) | (r < lower), 1.0, 0.0)


@ops.kernel_function
def excursion_start(outside, start, t):
    """Start [s] of the current excursion at time ``t`` [s] given the previous ``start``
    (NEVER: none) and ``outside`` (1.0 outside the band): NEVER when inside."""
    return ops.where(outside > 0.5, ops.where(start < 0.0, t, start), NEVER)


@ops.kernel_function
def persisted(outside, start, t, persist_min):
    """1.0 when the excursion begun at ``start`` [s] has lasted ``persist_min`` at ``t``."""
    lasted = ops.where(outside > 0.5, t - start, 0.0)
    return ops.where(lasted >= persist_min * 60.0 - 1e-9, 1.0, 0.0)


@ops.kernel_function
def torque_deficit(r, upper, lower, scale):
    """Estimated torque deficit [N·m] of a residual ``r``: its distance from the band's
    centre (U + L)/2, times ``scale`` [N·m per residual unit: 1 for torque residuals,
    k_t·G_d for the baseline's volts]."""
    return np.abs(r - 0.5 * (upper + lower)) * scale


@ops.kernel_function
def severity_class(deficit, medium_at, large_at):
    """1 small, 2 medium, 3 large for a torque ``deficit`` [N·m] against ``medium_at`` and
    ``large_at`` [N·m] (docs/envelope.md: the rule and its calibration)."""
    return ops.where(deficit >= large_at, 3.0, ops.where(deficit >= medium_at, 2.0, 1.0))


SEVERITY_PARAMS = (
    Param("scale", 1.0, unit="1", low=0.0, low_open=True,
          doc="N*m per residual unit (k_t*G_d for a residual in V)"),
    Param("medium_at", 2.0e-3, unit="N*m", low=0.0, low_open=True,
          doc="torque deficit from which a fault is medium"),
    Param("large_at", 6.0e-3, unit="N*m", low=0.0, low_open=True,
          doc="torque deficit from which a fault is large"),
)
"""The severity class's parameters, shared by PersistenceDecision and CusumDecision."""


def check_severity(values):
    """check_values of a block with SEVERITY_PARAMS (None: fine)."""
    if np.any(np.asarray(values["large_at"]) <= np.asarray(values["medium_at"])):
        return "large_at must exceed medium_at"
    return None


def read_threshold_file(path: str) -> tuple[dict, dict]:
    """(arrays, metadata) of a threshold-curve file: ``times_min``, ``mean``, ``std``
    (float64, equal lengths) and the scalar settings; ValueError (one line) when the file
    is unreadable, of another version or inconsistent (a file that is no .npz archive is
    refused before numpy reads it: never numpy's pickle hint)."""
    if not os.path.isfile(path) or not zipfile.is_zipfile(path):
        raise ValueError(f"{path}: not a threshold file (no .npz archive there)")
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["_manifest"]))
            arrays = {k: np.asarray(data[k], dtype=np.float64)
                      for k in ("times_min", "mean", "std")}
    except KeyError as exc:  # another .npz (a model file): name what is missing
        missing = str(exc.args[0]).split()[0] if exc.args else "?"
        raise ValueError(f"{path}: not a threshold file (it has no {missing} array: "
                         "another kind of .npz, a model file?)") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{path}: not a threshold file ({type(exc).__name__})") from None
    if not isinstance(meta, dict) or meta.pop("format_version", None) != THRESHOLD_FORMAT:
        raise ValueError(f"{path}: unsupported threshold file version")
    n = arrays["times_min"].shape
    if len(n) != 1 or arrays["mean"].shape != n or arrays["std"].shape != n:
        raise ValueError(f"{path}: threshold curves of different lengths")
    return arrays, meta


def _curves(path: str) -> dict:
    """ThresholdComparator parameters from a threshold-curve file."""
    arrays, meta = read_threshold_file(path)
    try:
        up = band(arrays["mean"], arrays["std"], float(meta.get("std_floor", 0.0)),
                  float(meta["alpha_upper"]))
        lo = band(arrays["mean"], arrays["std"], float(meta.get("std_floor", 0.0)),
                  float(meta["alpha_lower"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path}: bad threshold metadata ({exc})") from None
    return {"times_min": arrays["times_min"].tolist(), "upper": up.tolist(),
            "lower": lo.tolist()}


def _meta(path: str, key: str, kind=float):
    meta = read_threshold_file(path)[1]
    try:
        return kind(meta[key])
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"{path}: the threshold file has no valid {key!r}") from None


class MovingAverage(Block):
    """Mean of the last ``window`` samples.  y[k] = (1/m)·Σ_{j=k-m+1..k} u[j],  m = min(k+1, window)

    The thesis filters the residual over 250 samples (25 min) for recall thresholds and
    305 for training thresholds (section 3.3.3). Until ``window`` samples exist, the mean is
    over those seen so far.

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
        START,
    )
    files = (FileParam("curves", lambda path: {"window": _meta(path, "window", int)},
                       doc="threshold-curve file: its window"),)
    states = (StateVar("buffer", "like:u", size=lambda p: int(p.window),
                       doc="ring buffer of the last window inputs"),
              StateVar("count", "samples", doc="samples seen, capped at window"),
              StateVar("position", "samples", doc="where the next sample goes"))
    rate = Rate.discrete("period_s")
    vectorized = False  # a ring buffer: loops and data-dependent indexing

    @staticmethod
    def output(t, x, u, p):
        if t < p.start_s - 1e-9:
            return (u.u,)
        n = x.shape[0] - 2
        count = int(x[n])
        pos = int(x[n + 1])
        total = u.u
        for j in range(count):
            if count < n or j != pos:  # the oldest sample leaves when the buffer is full
                total = total + x[j]  # not +=: u.u may be a view of the signal
        return (total / min(count + 1, n),)

    @staticmethod
    def update(t, x, u, p, w):
        new = x.copy()
        if t < p.start_s - 1e-9:
            return new
        n = x.shape[0] - 2
        pos = int(x[n + 1])
        new[pos] = u.u
        new[n] = min(x[n] + 1.0, float(n))
        new[n + 1] = float((pos + 1) % n)
        return new


class ThresholdComparator(Block):
    """Is the residual outside its band?  out = [r > U(τ)] or [r < L(τ)],  τ = t - t_change

    The thresholds are curves of the time since the last setpoint change (thesis section
    3.3.3: mean ± α·σ of fault-free residuals), interpolated linearly in ``times_min`` and
    held at their last values. A setpoint change is seen as any change of the input
    ``setpoint`` between samples; before the first change, τ counts from t = 0.

    Example
    -------
    ``band: {type: ThresholdComparator, params: {times_min: [0, 60],
    upper: [1.0e-3, 1.0e-4], lower: [-1.0e-3, -1.0e-4]}}``
    """

    inputs = (In("residual"), In("setpoint", unit="rad"))
    outputs = (
        Out("outside", unit="1"),
        Out("upper", unit="like:residual"),
        Out("lower", unit="like:residual"),
        Out("since_min", unit="min"),
    )
    params = (
        Param("times_min", [0.0], unit="min", kind="array", low=0.0, doc="curve abscissae"),
        Param("upper", [1.0], unit="N*m", kind="array", doc="upper threshold curve"),
        Param("lower", [-1.0], unit="N*m", kind="array", doc="lower threshold curve"),
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
        START,
    )
    files = (FileParam("curves", _curves, doc="threshold-curve file: times_min, upper, lower"),)
    states = (StateVar("changed_s", "s", "start_s", doc="time of the last setpoint change"),
              StateVar("setpoint", "rad", doc="the setpoint seen last"))
    rate = Rate.discrete("period_s")
    vectorized = False  # np.interp and branches on the values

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

    @staticmethod
    def output(t, x, u, p):
        changed = x[1] != u.setpoint and t > p.start_s
        since = 0.0 if changed else max(t - x[0], 0.0) / 60.0
        times = np.atleast_1d(p.times_min)
        upper = np.interp(since, times, np.atleast_1d(p.upper))
        lower = np.interp(since, times, np.atleast_1d(p.lower))
        outside = outside_band(u.residual, upper, lower) if t >= p.start_s - 1e-9 else 0.0
        return outside, upper, lower, since

    @staticmethod
    def update(t, x, u, p, w):
        changed = x[1] != u.setpoint and t > p.start_s
        return (t if changed else x[0], u.setpoint)


class PersistenceDecision(Block):
    """Fault flag after a long enough excursion.  flag = [outside for ≥ persist_min]

    Thesis section 3.3.4: a fault is declared when the filtered residual stays outside
    its band continuously for 20 minutes; shorter excursions are not false alarms. The flag
    is not latched: it drops when the residual returns inside the band (a fault removed).

    It also reports the fault's severity (thesis section 3.3: "fault magnitude symptoms
    such as small, medium, large"): the class of the torque deficit d = |r − (U + L)/2|·scale
    [N·m] at the declaration (:func:`torque_deficit`, :func:`severity_class`), held while
    the flag is up. The axis is the wheel the block sits on.

    Example
    -------
    ``decision: {type: PersistenceDecision, params: {persist_min: 20.0}}`` fed by a
    ThresholdComparator's ``outside``, ``upper``, ``lower`` and the filtered residual.
    """

    inputs = (In("outside", unit="1"), In("residual"), In("upper", unit="like:residual"),
              In("lower", unit="like:residual"))
    outputs = (Out("flag", unit="1", depends_on=("outside",)),
               Out("onset_min", unit="min", depends_on=("outside",)),
               Out("severity", unit="1"))
    params = (
        Param("persist_min", 20.0, unit="min", low=0.0, low_open=True,
              doc="required excursion length"),
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
        *SEVERITY_PARAMS,
    )
    files = (FileParam("curves", lambda path: {"persist_min": _meta(path, "persist_min")},
                       doc="threshold-curve file: its persist_min"),)
    states = (StateVar("start_s", "s", NEVER,
                       doc="start of the current excursion, -1 inside the band"),
              StateVar("held", "1", doc="the class given at the declaration, 0 before it"))
    rate = Rate.discrete("period_s")

    @classmethod
    def check_values(cls, values):
        return check_severity(values)

    @staticmethod
    def output(t, x, u, p):
        # Declared at (first sample outside) + persist_min, if still outside then.
        start = excursion_start(u.outside, x[0], t)
        flag = persisted(u.outside, start, t, p.persist_min)
        cls = severity_class(torque_deficit(u.residual, u.upper, u.lower, p.scale),
                             p.medium_at, p.large_at)
        held = ops.where(flag > 0.5, ops.where(x[1] > 0.5, x[1], cls), 0.0)
        return flag, ops.where(u.outside > 0.5, start / 60.0, NEVER), held

    @staticmethod
    def update(t, x, u, p, w):
        start = excursion_start(u.outside, x[0], t)
        flag = persisted(u.outside, start, t, p.persist_min)
        cls = severity_class(torque_deficit(u.residual, u.upper, u.lower, p.scale),
                             p.medium_at, p.large_at)
        return (start, ops.where(flag > 0.5, ops.where(x[1] > 0.5, x[1], cls), 0.0))


BLOCKS = (MovingAverage, ThresholdComparator, PersistenceDecision)
