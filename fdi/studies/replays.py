"""The detector and decision diagrams run on a sweep's logged 6-s telemetry (runtime/replay.py).

The studies simulate the plant once (fdi/scenarios/sweep.py) and run every detector chain
of diagrams/fdi/ on its logs by replay, one wheel at a time: :func:`detector` plays the
telemetry into diagrams/fdi/detectors/NAME.yaml (residual generator and its decision),
:func:`decision` a residual and the setpoint into decision.yaml or decision_cusum.yaml;
:func:`isolation` the three wheels' flags and severities into isolation_mask.yaml.
So the studies compute nothing a block computes: the numbers are the blocks' own, bit for
bit what the same chain gives in the loop (tests/fdi/test_replay.py).

Records are (B, T) with time on the last axis, as a Sweep holds them: samples every 6 s
from t = 6 s (a sweep keeps no t = 0 sample). The replay runs from t = 0, whose row the
chains skip (their ``start_s`` = 6 s): it is the first sample repeated, and it is dropped
from the outputs. Replays run compiled (numba, one build per chain structure, cached).
"""

from __future__ import annotations

import hashlib
import os

import numpy as np

from acsflow.fdi.decision.thresholds import Thresholds
from acsflow.fdi.observers.detectors import MODELS_DIR, SPEC, Detector
from acsflow.runtime.manifest import REPO

FDI_DIR = os.path.join(REPO, "diagrams", "fdi")
DECISION = os.path.join(FDI_DIR, "decision.yaml")
DECISION_CUSUM = os.path.join(FDI_DIR, "decision_cusum.yaml")
ISOLATION = os.path.join(FDI_DIR, "isolation_mask.yaml")
INPORTS = ("command", "clipped", "torque", "speed", "mean_speed", "setpoint")
"""What a detector reads (every file of detectors/ has these inports). Records without
``mean_speed`` (the 6-s mean speed a tachometer telemeters) replay the physics detectors
with ``mean_speed_known`` false: the viscous term at the trapezoid of the end speeds."""
BACKEND = "compiled"


def _cache_dir() -> str:
    from acsflow.fdi.scenarios.sweep import CACHE_DIR

    return os.path.join(CACHE_DIR, "replay_files")


def curves_file(th: Thresholds) -> str:
    """``th`` as a threshold-curve file (what the decision blocks read), written once into
    the data cache under its content's hash."""
    h = hashlib.sha256(repr((th.times_min.tobytes(), th.mean.tobytes(), th.std.tobytes(),
                             th.alpha_upper, th.alpha_lower, th.window, th.sample_s,
                             th.persist_min, th.approach, th.std_floor)).encode())
    path = os.path.join(_cache_dir(), f"curves_{h.hexdigest()[:20]}.npz")
    if not os.path.isfile(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        th.save(path)
    return path


def window_curves(window: int) -> str:
    """A curves file that only sets the moving average's ``window`` (band [0, 0]): for a
    chain whose filtered residual and clock are all that is read."""
    one = np.zeros(1)
    return curves_file(Thresholds(one, one, one, 1.0, -1.0, int(window)))


def physics_model_file(c_tau, c_u) -> str:
    """A PhysicsWheelObserver correction as a model file (data cache, by content)."""
    from acsflow.fdi.observers import physics

    c_tau, c_u = np.asarray(c_tau, float), np.asarray(c_u, float)
    h = hashlib.sha256(c_tau.tobytes() + c_u.tobytes()).hexdigest()[:20]
    path = os.path.join(_cache_dir(), f"physics_{h}.npz")
    if not os.path.isfile(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        physics.save_model(path, c_tau, c_u, {"trained_on": "a replay's correction"})
    return path


def play(path: str, records: dict, sets: dict | None = None, batch: dict | None = None,
         log=()) -> dict[str, np.ndarray]:
    """Outputs (B, T[, n]) of the subsystem file ``path`` replayed on ``records`` (inport ->
    (B, T) or (B, T, n) from t = 6 s), with its parameters ``sets`` and per-scenario
    ``batch``."""
    from acsflow.fdi.registry import REGISTRY
    from acsflow.runtime.replay import replay

    inputs = {}
    for port, a in records.items():
        a = np.asarray(a, dtype=np.float64)
        inputs[port] = np.moveaxis(np.concatenate([a[:, :1], a], axis=1), 0, 1)  # t = 0 row
    out = replay(path, inputs, REGISTRY, period=6.0, dt=6.0, sets=sets,
                 batch={k: list(v) for k, v in (batch or {}).items()}, log=log,
                 backend=BACKEND)
    return {k: np.ascontiguousarray(np.moveaxis(v[1:], 0, 1)) for k, v in out.signals.items()}


def detector(name: str, axis: str, records: dict, temperature_c, curves: str | None = None,
             model: str | None = None, sets: dict | None = None,
             log=()) -> dict[str, np.ndarray]:
    """Outputs (B, T) of diagrams/fdi/detectors/NAME.yaml on ``axis``'s wheel from its
    telemetry ``records`` (inport -> (B, T): command, clipped, torque, speed, mean_speed,
    setpoint; without mean_speed, a physics detector uses the trapezoid of the end speeds),
    the bearing temperatures (B,) [degC]; ``curves``: its threshold-curve file (default
    the committed one of ``axis``), ``model``: its trained file (default its own)."""
    temps = np.broadcast_to(np.asarray(temperature_c, float),
                            np.shape(next(iter(records.values())))[:1])
    spec = SPEC[name]
    own = {"model": model or Detector(spec).model_of(axis)}
    if name.startswith("physics") and "mean_speed" not in records:
        own["mean_speed_known"] = False
    if curves is not None:
        own["curves"] = curves
    elif not name.startswith("physics"):
        own["curves"] = os.path.join(MODELS_DIR, spec.curves.format(axis=axis))
    return play(spec.file,
                {k: v for k, v in records.items() if k in INPORTS},
                {**own, **(sets or {})}, {"temperature_c": temps}, log)


def decision(residual, setpoint, curves: str, cusum: bool = False,
             sets: dict | None = None, log=()) -> dict[str, np.ndarray]:
    """Outputs (B, T) of decision.yaml (or, ``cusum``, decision_cusum.yaml) deciding the
    raw ``residual`` (B, T) against ``curves`` after the ``setpoint`` (B, T) [rad]."""
    return play(DECISION_CUSUM if cusum else DECISION,
                {"residual": residual, "setpoint": setpoint},
                {"curves": curves, **(sets or {})}, log=log)


def decision_flags(residual, setpoint):
    """``flags_of(curves)`` for thresholds.search_alphas: the (B, T) flags of decision.yaml
    deciding the raw ``residual`` after ``setpoint`` (B, T) with those curves."""
    return lambda th: decision(residual, setpoint, curves_file(th))["flag"] > 0.5


def isolation(flag, severity, sets: dict | None = None) -> dict[str, np.ndarray]:
    """Outputs (B, T, n) of isolation_mask.yaml (IsolationMask) on the wheels' raw ``flag``
    and ``severity`` (B, T, n: one chain's per-wheel decisions, n = 3 wheels): ``flag``
    raised, ``held``."""
    return play(ISOLATION, {"flag": flag, "severity": severity}, sets)
