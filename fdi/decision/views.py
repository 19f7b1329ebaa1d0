"""What a run's detectors decided, read from its logged signals (the blocks computed them).

A detector (diagrams/fdi/detectors/*.yaml) logs its filtered residual, band, ``outside``,
fault flag and the excursion's start (``onset_min``, PersistenceDecision); an
:class:`AxisView` holds them as (B, T) records of one wheel: ``detect.*`` of
diagrams/fdi/axis.yaml, or one component of the ``fdi.*`` 3-vectors of diagrams/fdi/acs.yaml.
The magnitude class of a declaration comes from the filtered residual at the declaration,
relative to the band (our choice): small < 10 x the band's half-width, medium < 100 x,
large above.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from acsflow.fdi.plant import AXES
from acsflow.fdi.signals import Sweep

DETECT = ("filtered", "upper", "lower", "outside", "flag", "onset_min")
"""The outports of a detector a view reads."""


@dataclass(frozen=True)
class AxisView:
    """One wheel's decided records (B, T): filtered residual, band, outside (bool), flag
    (bool), excursion start [min] (-1 inside the band); ``time_min`` (T,)."""

    filtered: np.ndarray
    upper: np.ndarray
    lower: np.ndarray
    outside: np.ndarray
    flag: np.ndarray
    onset_min: np.ndarray
    time_min: np.ndarray

    def first_flag_min(self, after_min: float = 0.0) -> np.ndarray:
        """Time (min) of the first flag at or after ``after_min`` per scenario (NaN: none)."""
        hit = self.flag & (self.time_min >= after_min)
        return np.where(hit.any(axis=-1), self.time_min[np.argmax(hit, axis=-1)], np.nan)

    def declared(self, b: int) -> list[dict]:
        """Rising edges of the flag: declaration time, excursion start, magnitude class."""
        flag = self.flag[b]
        out = []
        for k in np.flatnonzero(flag & ~np.concatenate([[False], flag[:-1]])):
            half = max(0.5 * (self.upper[b, k] - self.lower[b, k]), 1e-300)
            mid = 0.5 * (self.upper[b, k] + self.lower[b, k])
            level = abs(self.filtered[b, k] - mid) / half
            size = "small" if level < 10 else "medium" if level < 100 else "large"
            out.append({"time_min": float(self.time_min[k]),
                        "onset_min": float(self.onset_min[b, k]), "magnitude": size})
        return out


def view(sw, prefix: str = "detect.", component: int | None = None) -> AxisView:
    """The detector outports ``prefix + name`` of a sweep (fdi/scenarios/sweep.py), or their
    ``component`` of a three-axis run."""
    get = {k: sw[prefix + k] if component is None else sw[prefix + k][..., component]
           for k in DETECT}
    return AxisView(get["filtered"], get["upper"], get["lower"], get["outside"] > 0.5,
                    get["flag"] > 0.5, get["onset_min"], sw.time_min)


def views(sw, prefix: str = "fdi.") -> dict[str, AxisView]:
    """Every wheel of a three-axis run with the detectors of diagrams/fdi/acs.yaml."""
    return {axis: view(sw, prefix, i) for i, axis in enumerate(AXES)}


def signals(prefix: str = "detect.") -> tuple[str, ...]:
    """The logged signals :func:`view` reads."""
    return tuple(prefix + k for k in DETECT)


def run_declarations(results) -> list[list[dict]]:
    """Per scenario of a three-axis run with detectors, every declaration (axis, time,
    excursion start, magnitude class) by time: what ``acsflow run --out`` keeps in its
    metadata (``fdi_declarations``)."""
    from acsflow.fdi.decision.scoring import declarations

    decided = views(Sweep.of_results(results))
    return [declarations(decided, b) for b in range(decided[AXES[0]].flag.shape[0])]
