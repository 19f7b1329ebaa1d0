"""The FDI signals of a simulation: 6-s averaged command and reaction torque per axis, and
the :class:`Sweep` every study holds its logged records in.

Diagrams log them as ``<prefix>command_avg.y`` and ``<prefix>torque_avg.y`` (the loop of
axis.yaml, at ``prefix`` ``axis/`` inside another diagram), each the mean over the sample
that ends at the logged time; the first logged sample (t = 0) has no past and is dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from acsflow.fdi.plant import AXES
from acsflow.runtime.results import Results


@dataclass(frozen=True)
class AxisSignals:
    """(B, T) records sampled every ``sample_s``: command [V], torque [N·m], setpoint [rad]."""

    time_s: np.ndarray
    command: np.ndarray
    torque: np.ndarray
    setpoint: np.ndarray
    sample_s: float

    def scenario(self, b: int) -> AxisSignals:
        return AxisSignals(self.time_s, self.command[b:b + 1], self.torque[b:b + 1],
                           self.setpoint[b:b + 1], self.sample_s)




def extract(results: Results, command: str, torque: str, setpoint: str,
            component: int | None = None) -> AxisSignals:
    """Records of the named signals; ``component`` picks one axis of 3-vector signals."""
    def get(key):
        if key not in results.signals:
            have = ", ".join(sorted(results.signals))
            raise KeyError(f"results have no signal {key!r} (logged: {have})")
        value = np.asarray(results.signals[key], dtype=np.float64)[1:]
        if component is not None:
            value = value[..., component]
        return value.T

    time = np.asarray(results.time)[1:]
    sample_s = float(time[1] - time[0]) if len(time) > 1 else 6.0
    return AxisSignals(time, get(command), get(torque), get(setpoint), sample_s)


def axis_signals(results: Results, prefix: str = "axis/") -> AxisSignals:
    """One loop of axis.yaml (at ``prefix`` inside the logged diagram)."""
    return extract(results, f"{prefix}command_avg.y", f"{prefix}torque_avg.y",
                   f"{prefix}setpoint.angle")


def acs_signals(results: Results, axis: str, prefix: str = "acs.") -> AxisSignals:
    """One axis (roll, pitch or yaw) of the three-axis diagram acs.yaml."""
    return extract(results, f"{prefix}command_avg", f"{prefix}torque_avg",
                   f"{prefix}setpoint", AXES.index(axis))


@dataclass(frozen=True)
class Sweep:
    """Logged signals of B scenarios: ``signals[name]`` (B, T[, ...]), times (T,) in s."""

    time_s: np.ndarray
    signals: dict
    cases: list
    sample_s: float

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    @property
    def time_min(self) -> np.ndarray:
        return self.time_s / 60.0

    def select(self, rows) -> Sweep:
        rows = np.asarray(rows)
        idx = np.flatnonzero(rows) if rows.dtype == bool else rows
        return Sweep(self.time_s, {k: v[idx] for k, v in self.signals.items()},
                     [self.cases[i] for i in idx], self.sample_s)

    @classmethod
    def of_results(cls, results: Results) -> Sweep:
        """A run's Results (``acsflow run ... --out F.npz``) as a Sweep: every logged signal
        (B, T, ...) without the t = 0 sample, as the studies keep them."""
        t = np.asarray(results.time, float)[1:]
        sig = {k: np.moveaxis(np.asarray(v, float)[1:], 0, 1) for k, v in results.signals.items()}
        batch = next(iter(sig.values())).shape[0]
        return cls(t, sig, [{}] * batch, float(t[1] - t[0]))
