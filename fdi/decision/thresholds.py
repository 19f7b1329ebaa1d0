"""Threshold curves from fault-free residuals (thesis section 3.3.3), and their files.

Fault-free runs, each starting with a setpoint change, give filtered residual records
(logged in the loop: the detector's MovingAverage) aligned on the time since that change
(the ThresholdComparator's ``since_min``). Per sample: the mean m(τ) and standard deviation
s(τ) over runs; the band is [m + α_lower·s, m + α_upper·s] (α_lower < 0). The recall
approach filters over 250 samples with α = +3 or +5 / -5, the training approach over 305
with α = +25 / -9. ``search_alphas`` finds the smallest α giving no false alarm on other
fault-free records, times a safety margin, the flags being the decision diagram's on them
(replayed by the caller: fdi/studies/replays.py).

Beyond the thesis, s(τ) may be floored (``std_floor``) by the pooled standard deviation of
every filtered sample from ``steady_min`` after the change on (``build(steady_min=60)``).
An observer that explains the fault-free torque well leaves residuals that differ between
runs by a few 1e-7 N·m at a given τ; the per-τ s(τ) of a handful of runs then
underestimates how far an unseen run wanders, and α·s(τ) flags it. The pooled s covers the
spread over the whole steady part at once (measured: yaw, the 'referenced' observer).

A threshold file records what it is for: the detector, the axis and the sha256 of the
model the curves were designed with; ``acsflow run/check`` refuses curves in a slot of
another detector, model or axis (fdi/observers/identity.py, which stamps the files).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass

import numpy as np

from acsflow.blocks.detection import THRESHOLD_FORMAT, band, read_threshold_file
from acsflow.runtime.results import atomic_write

FORMAT_VERSION = THRESHOLD_FORMAT
APPROACHES = {"recall": (250, 5.0, -5.0), "training": (305, 25.0, -9.0)}
ALPHA_MAX = 1e6
"""The widest band a curves file holds, |α| [R]: the α search opens one side with it."""
"""Thesis settings by approach: (window in samples, α_upper, α_lower)."""


@dataclass(frozen=True)
class Thresholds:
    """Threshold curves: ``times_min`` since the setpoint change, mean and std (N·m)."""

    times_min: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    alpha_upper: float
    alpha_lower: float
    window: int
    sample_s: float = 6.0
    persist_min: float = 20.0
    approach: str = "recall"
    std_floor: float = 0.0  # N·m; s(τ) is taken as max(s(τ), std_floor)
    detector: str = ""  # what the curves are for (fdi/observers/identity.py): the detector,
    axis: str = ""  # the axis ("" every axis) and
    model_sha256: str = ""  # the model they were designed with ("" none)

    @property
    def spread(self) -> np.ndarray:
        return np.maximum(self.std, self.std_floor)

    @property
    def upper(self) -> np.ndarray:
        return band(self.mean, self.std, self.std_floor, self.alpha_upper)

    @property
    def lower(self) -> np.ndarray:
        return band(self.mean, self.std, self.std_floor, self.alpha_lower)

    def with_alphas(self, alpha_upper: float, alpha_lower: float) -> Thresholds:
        return Thresholds(**{**asdict(self), "alpha_upper": alpha_upper,
                             "alpha_lower": alpha_lower})

    # ----- files -----
    def save(self, path: str) -> None:
        meta = {k: v for k, v in asdict(self).items() if not isinstance(v, np.ndarray)}
        meta["format_version"] = FORMAT_VERSION
        arrays = {"times_min": self.times_min, "mean": self.mean, "std": self.std,
                  "_manifest": np.array(json.dumps(meta))}
        atomic_write(path, lambda fh: np.savez(fh, **arrays))

    @staticmethod
    def load(path: str) -> Thresholds:
        arrays, meta = read_threshold_file(path)  # the one reader (the blocks use it too)
        try:
            th = Thresholds(**arrays, **meta)
        except TypeError as exc:
            raise ValueError(f"{path}: bad threshold metadata ({exc})") from None
        th.check(path)
        return th

    def check(self, name: str) -> None:
        """Raise ValueError (one line naming the file and the field) for a value outside
        the sane ranges [R]: a window of 1-100000 samples, a sample period of 0-3600 s, a
        persistence of 0-10000 min, finite alphas with lower < upper, finite curves with
        std >= 0 on increasing times, a known approach."""
        def bad(field, value, rule):
            raise ValueError(f"{name}: {field} = {value!r} is out of bounds ({rule})")

        def number(v) -> bool:
            return isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v)

        if not (isinstance(self.window, int) and not isinstance(self.window, bool)
                and 1 <= self.window <= 100_000):
            bad("window", self.window, "an integer of 1-100000 samples")
        if not (number(self.sample_s) and 0 < self.sample_s <= 3600):
            bad("sample_s", self.sample_s, "0 < sample_s <= 3600 s")
        if not (number(self.persist_min) and 0 <= self.persist_min <= 10_000):
            bad("persist_min", self.persist_min, "0-10000 min")
        for key in ("alpha_upper", "alpha_lower"):
            v = getattr(self, key)
            if not (number(v) and abs(v) <= ALPHA_MAX):
                bad(key, v, f"finite, |alpha| <= {ALPHA_MAX:g}")
        if not self.alpha_lower < self.alpha_upper:
            bad("alpha_lower", self.alpha_lower, f"below alpha_upper {self.alpha_upper:g}")
        if not (number(self.std_floor) and self.std_floor >= 0):
            bad("std_floor", self.std_floor, "finite, >= 0")
        if self.approach not in APPROACHES:
            bad("approach", self.approach, f"one of {', '.join(APPROACHES)}")
        for key in ("detector", "axis", "model_sha256"):
            if not isinstance(getattr(self, key), str):
                bad(key, getattr(self, key), "a string")
        if self.times_min.size == 0 or self.times_min.size > 10_000_000:
            bad("times_min", f"{self.times_min.size} samples", "1-1e7 samples")
        for key in ("times_min", "mean", "std"):
            if not np.all(np.isfinite(getattr(self, key))):
                bad(key, "NaN or inf", "finite")
        if np.any(np.diff(self.times_min) <= 0):
            bad("times_min", "not increasing", "strictly increasing")
        if np.any(self.std < 0):
            bad("std", float(self.std.min()), ">= 0")


def build(filtered: np.ndarray, since_min: np.ndarray, approach: str = "recall",
          sample_s: float = 6.0, alpha_upper: float | None = None,
          alpha_lower: float | None = None, steady_min: float | None = None) -> Thresholds:
    """Curves from fault-free filtered residual records (B, T) that start at a setpoint
    change, filtered over the approach's window, with their time since the last change
    ``since_min`` (B, T) [min].

    The statistics at each delay use every record that reaches it (later delays: fewer
    records). ``steady_min`` (minutes) sets ``std_floor`` to the pooled std of the filtered
    samples from then on (None: no floor, the thesis's recipe).
    """
    window, au, al = APPROACHES[approach]
    filtered, since_min = np.atleast_2d(filtered), np.atleast_2d(since_min)
    index = np.rint(since_min * 60.0 / sample_s).astype(int)
    n = int(index.max()) + 1
    total = np.zeros(n)
    squares = np.zeros(n)
    count = np.zeros(n)
    np.add.at(total, index, filtered)
    np.add.at(squares, index, filtered ** 2)
    np.add.at(count, index, 1.0)
    mean = total / np.maximum(count, 1.0)
    std = np.sqrt(np.maximum(squares / np.maximum(count, 1.0) - mean ** 2, 0.0))
    floor = 0.0
    if steady_min is not None:
        steady = since_min >= steady_min
        if not steady.any():
            raise ValueError(f"no fault-free sample {steady_min:g} min after a setpoint change")
        floor = float(np.std(filtered[steady]))
    return Thresholds(np.arange(n) * sample_s / 60.0, mean, std,
                      au if alpha_upper is None else alpha_upper,
                      al if alpha_lower is None else alpha_lower, window, sample_s,
                      approach=approach, std_floor=floor)


def blank(window: int, folder: str) -> str:
    """A threshold file that only sets the filter's ``window`` (band [0, 0]): what the
    design runs decide with, their filtered residuals being all they give (written once)."""
    path = os.path.join(folder, f"blank_curves_{window}.npz")
    if not os.path.isfile(path):
        os.makedirs(folder, exist_ok=True)
        approach = next(a for a, v in APPROACHES.items() if v[0] == window)
        Thresholds(np.zeros(1), np.zeros(1), np.zeros(1), 1.0, -1.0, window,
                   approach=approach).save(path)
    return path


def search_alphas(th: Thresholds, flags_of, margin: float = 1.25, grid=None,
                  floor: float = 0.0) -> Thresholds:
    """The smallest α_upper, -α_lower of ``grid`` with no fault flag on fault-free records,
    x margin; ``flags_of(curves)`` gives the (B, T) flags of the decision deciding those
    records with ``curves`` (the decision diagram replayed: fdi/studies/replays.py). A
    larger α widens the band, so the flags only shrink with it: bisection over the grid.

    ``floor`` bounds both from below (|α| >= floor): few records estimate the tails of the
    fault-free band poorly, so a statistical floor (the thesis's 3-5) guards unseen seeds.
    """
    grid = np.arange(0.5, 60.0, 0.25) if grid is None else np.asarray(grid)

    def smallest(clean) -> float:
        lo, hi = 0, len(grid) - 1  # the answer is in [lo, hi]; grid[-1] when none is clean
        while lo < hi:
            mid = (lo + hi) // 2
            lo, hi = (lo, mid) if clean(grid[mid]) else (mid + 1, hi)
        return float(grid[lo])

    def clean(au, al):
        return not np.any(flags_of(th.with_alphas(au, al)))

    upper = smallest(lambda a: clean(a, -ALPHA_MAX))
    lower = smallest(lambda a: clean(ALPHA_MAX, -a))
    return th.with_alphas(float(max(upper * margin, floor)), float(-max(lower * margin, floor)))
