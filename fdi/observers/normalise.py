"""Min-max scaling of signals to [-1, 1], with the factors kept for recall.

x_n = 2·(x − lo)/(hi − lo) − 1 per channel.  Min-max rather than zero-centred scaling:
a bias-free tanh network is odd-symmetric, and zero-centred data gave it spurious fixed
points in recurrent recall (reference/atdnn.md §2.5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MinMax:
    """Per-channel scaling factors: ``lo``, ``hi`` (C,) in the signal's own units."""

    lo: np.ndarray
    hi: np.ndarray

    @staticmethod
    def fit(x, axis_channels: bool = True) -> MinMax:
        """Factors from data ``x`` (..., C) (or (...,) for one channel when not axis_channels).

        A constant channel (hi == lo) gets hi = lo + 2, i.e. it maps to lo -> -1 with unit
        gain, so it never divides by zero.
        """
        x = np.asarray(x, np.float64)
        if not axis_channels:
            x = x[..., None]
        flat = x.reshape(-1, x.shape[-1])
        lo, hi = flat.min(axis=0), flat.max(axis=0)
        hi = np.where(hi > lo, hi, lo + 2.0)
        return MinMax(lo, hi)

    @staticmethod
    def fit_symmetric(x, axis_channels: bool = True) -> MinMax:
        """Factors lo = −max|x|, hi = +max|x|: zero stays zero. For signals whose
        operating point is zero (the referenced command and the torque of a steady wheel):
        a bias-free network is odd, so under min-max scaling the operating point sits off
        its origin, where its fixed points lie on a line through the origin, not the
        wheel's law (docs/envelope.md section 8)."""
        x = np.asarray(x, np.float64)
        if not axis_channels:
            x = x[..., None]
        top = np.abs(x.reshape(-1, x.shape[-1])).max(axis=0)
        top = np.where(top > 0, top, 1.0)
        return MinMax(-top, top)

    @staticmethod
    def identity(channels: int) -> MinMax:
        """No scaling: lo = −1, hi = +1."""
        return MinMax(-np.ones(channels), np.ones(channels))

    @property
    def channels(self) -> int:
        return int(np.size(self.lo))

    def apply(self, x):
        """Physical (..., C) -> normalised (..., C)."""
        return 2.0 * (np.asarray(x, np.float64) - self.lo) / (self.hi - self.lo) - 1.0

    def invert(self, xn):
        """Normalised (..., C) -> physical (..., C)."""
        return (np.asarray(xn, np.float64) + 1.0) * 0.5 * (self.hi - self.lo) + self.lo

    def gain(self):
        """d(x_n)/dx per channel (C,), e.g. to convert an error's sd to physical units."""
        return 2.0 / (self.hi - self.lo)
