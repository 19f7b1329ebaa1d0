"""What a run's detectors decided, read from its logged signals (the blocks computed them).

A detector (diagrams/fdi/detectors/*.yaml) logs its filtered residual, band, ``outside``,
fault flag, the excursion's start (``onset_min``) and the severity class (``severity``:
0 none, 1 small, 2 medium, 3 large; the decision block's, PersistenceDecision or
CusumDecision, from the torque deficit at the declaration); an
:class:`AxisView` holds them as (B, T) records of one wheel: ``detect.*`` of
diagrams/fdi/axis.yaml, or one component of the ``fdi.*`` 3-vectors of diagrams/fdi/acs.yaml.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from acsflow.fdi.plant import AXES
from acsflow.fdi.signals import Sweep
from acsflow.fdi.vocabulary import Declaration

DETECT = ("filtered", "upper", "lower", "outside", "flag", "onset_min", "severity")
SEVERITY = {1: "small", 2: "medium", 3: "large"}
"""The severity outport's classes."""
"""The outports of a detector a view reads."""


@dataclass(frozen=True)
class AxisView:
    """One wheel's decided records (B, T): filtered residual, band, outside (bool), flag
    (bool), excursion start [min] (-1 inside the band), severity class (0-3);
    ``time_min`` (T,)."""

    filtered: np.ndarray
    upper: np.ndarray
    lower: np.ndarray
    outside: np.ndarray
    flag: np.ndarray
    onset_min: np.ndarray
    severity: np.ndarray
    time_min: np.ndarray

    def first_flag_min(self, after_min: float = 0.0) -> np.ndarray:
        """Time (min) of the first flag at or after ``after_min`` per scenario (NaN: none)."""
        hit = self.flag & (self.time_min >= after_min)
        return np.where(hit.any(axis=-1), self.time_min[np.argmax(hit, axis=-1)], np.nan)

    def declared(self, b: int, axis: str) -> list[Declaration]:
        """Rising edges of the flag of ``axis``'s wheel: declaration time, excursion start,
        and the magnitude class the block gave (its ``severity``)."""
        flag = self.flag[b]
        return [Declaration(axis, float(self.time_min[k]), float(self.onset_min[b, k]),
                            SEVERITY.get(int(round(self.severity[b, k]))))
                for k in np.flatnonzero(flag & ~np.concatenate([[False], flag[:-1]]))]


def view(sw, prefix: str = "detect.", component: int | None = None) -> AxisView:
    """The detector outports ``prefix + name`` of a sweep (fdi/scenarios/sweep.py), or their
    ``component`` of a three-axis run."""
    get = {k: sw[prefix + k] if component is None else sw[prefix + k][..., component]
           for k in DETECT}
    return AxisView(get["filtered"], get["upper"], get["lower"], get["outside"] > 0.5,
                    get["flag"] > 0.5, get["onset_min"], get["severity"], sw.time_min)


def views(sw, prefix: str = "fdi.") -> dict[str, AxisView]:
    """Every wheel of a three-axis run with the detectors of diagrams/fdi/acs.yaml."""
    return {axis: view(sw, prefix, i) for i, axis in enumerate(AXES)}


def run_views(sw, axis: str = "yaw") -> dict[str, AxisView]:
    """The detectors of any run: the three wheels of diagrams/fdi/acs.yaml (``fdi.*``) or
    the one of diagrams/fdi/axis.yaml (``detect.*``, named ``axis``); KeyError naming the
    signals it looked for."""
    if all(k in sw.signals for k in signals("fdi.")):
        return views(sw, "fdi.")
    if all(k in sw.signals for k in signals("detect.")):
        return {axis: view(sw, "detect.")}
    raise KeyError(f"no detector signals (fdi.{{{','.join(DETECT)}}} of diagrams/fdi/acs.yaml, "
                   "or detect.* of diagrams/fdi/axis.yaml)")


def signals(prefix: str = "detect.") -> tuple[str, ...]:
    """The logged signals :func:`view` reads."""
    return tuple(prefix + k for k in DETECT)


def run_declarations(results) -> list[list[dict]]:
    """Per scenario of a run with detectors (three-axis or one-axis), every declaration (axis,
    time, excursion start, magnitude class) by time as a mapping: what ``acsflow run --out``
    keeps in its metadata (``fdi_declarations``)."""
    from acsflow.fdi.decision.scoring import declarations

    decided = run_views(Sweep.of_results(results))
    keys = ("axis", "time_min", "onset_min", "magnitude")
    return [[{k: getattr(d, k) for k in keys} for d in declarations(decided, b)]
            for b in range(next(iter(decided.values())).flag.shape[0])]
