"""The FDI decision chain on whole residual records (numpy, batched over scenarios).

The same arithmetic as the diagram blocks MovingAverage, ThresholdComparator and
PersistenceDecision (acsflow.blocks.detection), applied offline to (B, T) arrays sampled
every ``sample_s``: sweeps compute residuals once and decide for many threshold settings.
A test checks that the two give the same flags.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def moving_average(r: np.ndarray, window: int) -> np.ndarray:
    """Mean of the last ``window`` samples along the last axis (fewer at the start)."""
    r = np.asarray(r, dtype=np.float64)
    c = np.cumsum(r, axis=-1)
    out = np.empty_like(r)
    n = r.shape[-1]
    head = min(window, n)
    out[..., :head] = c[..., :head] / np.arange(1, head + 1)
    if n > window:
        out[..., window:] = (c[..., window:] - c[..., :-window]) / window
    return out


def minutes_since_change(setpoint: np.ndarray, sample_s: float) -> np.ndarray:
    """Minutes since the last setpoint change (from t = 0 before the first)."""
    setpoint = np.atleast_2d(setpoint)
    b, n = setpoint.shape
    k = np.arange(n)
    changed = np.zeros((b, n), dtype=bool)
    changed[:, 1:] = setpoint[:, 1:] != setpoint[:, :-1]
    last = np.maximum.accumulate(np.where(changed, k, 0), axis=1)
    return (k - last) * sample_s / 60.0


@dataclass(frozen=True)
class Decision:
    """Per scenario and sample: outside the band, fault flag, onset of the excursion (min);
    ``time_min`` (T,) are the sample times."""

    outside: np.ndarray
    flag: np.ndarray
    onset_min: np.ndarray
    time_min: np.ndarray

    def first_flag_min(self, after_min: float = 0.0) -> np.ndarray:
        """Time (min) of the first flag at or after ``after_min`` per scenario (NaN: none)."""
        t = self.time_min
        hit = self.flag.astype(bool) & (t >= after_min)
        first = np.argmax(hit, axis=-1)
        return np.where(hit.any(axis=-1), t[first], np.nan)


def decide(filtered: np.ndarray, since_min: np.ndarray, times_min, upper, lower,
           sample_s: float, persist_min: float = 20.0, time_min=None) -> Decision:
    """Compare with the threshold curves and apply the persistence rule (section 3.3.4).

    ``time_min`` are the sample times (default: k·sample_s from t = 0).
    """
    up = np.interp(since_min, times_min, upper)
    lo = np.interp(since_min, times_min, lower)
    return decide_band(filtered, up, lo, sample_s, persist_min, time_min)


def decide_band(filtered: np.ndarray, up: np.ndarray, lo: np.ndarray, sample_s: float,
                persist_min: float = 20.0, time_min=None) -> Decision:
    """The persistence rule against a band given per sample (``up``, ``lo``: (B, T))."""
    outside = (filtered > up) | (filtered < lo)
    n = outside.shape[1]
    t = np.arange(n) * sample_s / 60.0 if time_min is None else np.asarray(time_min, float)
    return persist(outside, t, persist_min)


def both(a: Decision, b: Decision, persist_min: float = 20.0) -> Decision:
    """The persistence rule on samples outside both bands (a residual confirmed by a second,
    independent one: fdi/detectors.py Confirmed)."""
    return persist(a.outside & b.outside, a.time_min, persist_min)


def persist(outside: np.ndarray, t: np.ndarray, persist_min: float = 20.0) -> Decision:
    """Flag where ``outside`` (B, T) has lasted ``persist_min`` at sample times ``t`` (min)."""
    n = outside.shape[1]
    k = np.arange(n)
    # start index of the current run of "outside" samples
    breaks = np.where(~outside, k, -1)
    last_inside = np.maximum.accumulate(breaks, axis=1)
    start = np.minimum(last_inside + 1, n - 1)
    lasted_min = t - t[start]
    flag = outside & (lasted_min >= persist_min - 1e-9 / 60.0)
    onset = np.where(outside, t[start], -1.0)
    return Decision(outside, flag, onset, t)
