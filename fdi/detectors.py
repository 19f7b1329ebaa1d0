"""The residual generators the FDI studies can run: the ATDNN and its rivals, by name.

A name ``A&B`` (e.g. ``atdnn&linear``) is generator A confirmed by B (:class:`Confirmed`):
each residual is filtered and compared with its own threshold curves, and a fault is
declared after 20 min outside *both* bands. Two residuals that fail differently are then
needed to agree: the ATDNN mis-estimates a sustained load on a healthy wheel (its
steady-state gain is 0.1-0.5), the linear wheel model a sample in which the wheel's speed
falls by tens of rad/s (coming off its 66.5-rad/s top speed at full braking torque).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from acsflow.fdi import plant

GRU_DIR = os.path.join("out", "models")
"""Where ``acsflow fdi train-gru`` writes the GRU rivals (AXIS_gru.npz); not committed."""
DETECTORS = ("atdnn", "linear", "baseline", "gru")


STEADY_LEVELS_V = (-0.01, -0.005, -0.002, 0.002, 0.005, 0.01)
"""Sustained referenced commands [V] for the steady-state gain (0.01 V = 5.5e-5 N·m)."""


def steady_gain(observer, levels=STEADY_LEVELS_V, samples: int = 2000) -> np.ndarray:
    """Each level's steady estimate over the healthy wheel's torque, -k_t·G_d·level: the
    observer's residual under a sustained load is (1 - gain) times that load. The command
    is the trim at 25 rad/s plus the level, the speed steady."""
    k = float(plant.torque_per_volt())
    u = plant.friction_trim_v(25.0) + np.repeat(np.asarray(levels, float)[:, None], samples, 1)
    torque = np.zeros_like(u)  # residual = 0 - estimate
    r = observer.residual_of(u, torque, np.full_like(u, 25.0))
    return r[:, -1] / (k * np.asarray(levels))


def known(name: str) -> bool:
    """``name`` is one of DETECTORS, or two of them joined by '&'."""
    parts = name.split("&")
    return len(parts) <= 2 and all(p in DETECTORS for p in parts)


@dataclass(frozen=True)
class Confirmed:
    """Residual generator ``primary`` confirmed by ``confirmer``: residual_of gives both."""

    primary: object
    confirmer: object

    @property
    def name(self) -> str:
        return f"{self.primary.name}&{self.confirmer.name}"

    def residual(self, sw, prefix: str = "axis/") -> tuple[np.ndarray, np.ndarray]:
        return self.primary.residual(sw, prefix), self.confirmer.residual(sw, prefix)

    def residual_of(self, *records, **kw) -> tuple[np.ndarray, np.ndarray]:
        return (self.primary.residual_of(*records, **kw),
                self.confirmer.residual_of(*records, **kw))


@dataclass(frozen=True)
class ConfirmedThresholds:
    """The threshold curves of both generators of a :class:`Confirmed`; the primary's
    curves stand for the pair in plots and tables (``window``, ``upper``, ...)."""

    primary: object
    confirmer: object

    def __getattr__(self, key):
        if key in ("primary", "confirmer"):  # not yet set (copy, unpickling)
            raise AttributeError(key)
        return getattr(self.primary, key)

    def decide(self, residual, setpoint, time_min=None):
        from acsflow.fdi.decision import both

        a = self.primary.decide(residual[0], setpoint, time_min)
        return both(a, self.confirmer.decide(residual[1], setpoint, time_min),
                    self.primary.persist_min)


def detector(name: str, axis: str, models_dir: str):
    """The residual generator ``name`` (one of DETECTORS, or ``A&B``: A confirmed by B) for
    ``axis``; ValueError (one line) for an unknown name or a missing or damaged model
    file."""
    if "&" in name:
        primary, _, confirmer = name.partition("&")
        return Confirmed(detector(primary, axis, models_dir),
                         detector(confirmer, axis, models_dir))
    from acsflow.fdi.gru import load_gru
    from acsflow.fdi.model import load_model
    from acsflow.fdi.rivals import LinearObserver
    from acsflow.fdi.study import Observer

    if name == "atdnn":
        return Observer(axis, load_model(os.path.join(models_dir, f"{axis}.npz")))
    if name == "linear":
        return LinearObserver()
    if name == "baseline":
        return Observer("baseline")
    if name == "gru":
        return load_gru(os.path.join(GRU_DIR, f"{axis}_gru.npz"))
    raise ValueError(f"unknown detector {name!r} (choose from {', '.join(DETECTORS)})")
