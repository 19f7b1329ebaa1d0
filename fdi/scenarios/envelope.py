"""The operating envelope as data (fdi/scenarios/envelope.yaml) and a seeded sampler of scenarios.

:func:`load` reads and checks an envelope file: every problem is one line naming the file,
the line and the key (``fdi/scenarios/envelope.yaml:12: wheel_speed: ...``), raised together as a
DiagramError. :func:`sample` draws healthy axis conditions from it with a seeded
generator (fdi/vocabulary.py Conditions): one makes a run of the one-axis diagram
diagrams/fdi/envelope_axis.yaml, three (one per axis) a three-axis run (the campaign);
fdi/scenarios/parameters.py writes their parameters.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from acsflow.fdi.plant import AXES
from acsflow.fdi.vocabulary import Conditions
from acsflow.runtime.errors import DiagramError, Where
from acsflow.runtime.manifest import REPO
from acsflow.runtime.yamlfile import load_yaml

ENVELOPE_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "envelope.yaml")
"""The committed envelope (issue #15)."""
AXIS_DIAGRAM = os.path.join(REPO, "diagrams", "fdi", "envelope_axis.yaml")
"""The one-axis diagram of the envelope's runs."""
NOMINAL_SIGMA = 5.68e-5
"""Eq 2.34's disturbance standard deviation, N·m."""

_RANGES = {  # key: (lowest allowed, highest allowed, unit) [R: sanity bounds of the plant]
    "setpoint_deg": (-90.0, 90.0, "deg"),
    "dwell_min": (1.0, 1e6, "min"),
    "wheel_speed": (0.0, 66.5, "rad/s"),          # the wheel's top speed at +5 V
    "temperature_c": (-30.0, 70.0, "degC"),       # eq 2.21 keeps tau_v > 0 there
    "torque_bias": (-5e-4, 5e-4, "N*m"),          # MomentumDump's default bound
    "torque_orbital": (0.0, 5e-4, "N*m"),
    "sigma_factor": (0.0, 10.0, "1"),
}


@dataclass(frozen=True)
class Envelope:
    """Ranges of the operating envelope ([low, high] tuples); see fdi/scenarios/envelope.yaml."""

    duration_min: float
    axes: tuple
    setpoint_deg: tuple
    min_slew_deg: float
    dwell_min: tuple
    wheel_speed: tuple
    temperature_c: tuple
    torque_bias: tuple
    torque_orbital: tuple
    sigma_factor: tuple
    momentum_dump: bool
    path: str = ""


def load(path: str = ENVELOPE_FILE) -> Envelope:
    """Read and check an envelope file; DiagramError with one line per problem."""
    data = load_yaml(path)
    problems: list[tuple[Where, str]] = []

    def where(key):
        lines = getattr(data, "lines", {}) or {}
        return Where(path, lines.get(key, getattr(data, "line", None)), key)

    def bad(key, msg):
        problems.append((where(key), msg))

    if not isinstance(data, dict):
        raise DiagramError([(Where(path, None, ""), "an envelope file is a mapping")])
    known = {f for f in Envelope.__dataclass_fields__ if f != "path"}
    for key in data:
        if key not in known | {"schema", "envelope", "description"}:
            bad(key, f"unknown key (known: {', '.join(sorted(known))})")
    if data.get("schema") != 1:
        bad("schema", f"must be 1, got {data.get('schema')!r}")
    values = {}

    def number(v) -> bool:
        return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)

    for key in sorted(known):
        if key not in data:
            bad(key, "missing")
            continue
        v = data[key]
        if key in _RANGES:
            lo, hi, unit = _RANGES[key]
            if not (isinstance(v, list) and len(v) == 2 and all(number(x) for x in v)):
                bad(key, f"must be a range [low, high] in {unit}, got {v!r}")
            elif v[0] > v[1]:
                bad(key, f"low {v[0]:g} exceeds high {v[1]:g}")
            elif v[0] < lo or v[1] > hi:
                bad(key, f"{v!r} leaves the plant's valid range [{lo:g}, {hi:g}] {unit}")
            else:
                values[key] = (float(v[0]), float(v[1]))
        elif key == "axes":
            if not (isinstance(v, list) and v and all(a in AXES for a in v)):
                bad(key, f"must be a non-empty list of {', '.join(AXES)}, got {v!r}")
            else:
                values[key] = tuple(v)
        elif key == "momentum_dump":
            if not isinstance(v, bool):
                bad(key, f"must be true or false, got {v!r}")
            else:
                values[key] = v
        elif key in ("duration_min", "min_slew_deg"):
            if not (number(v) and v > 0):
                bad(key, f"must be a number > 0, got {v!r}")
            else:
                values[key] = float(v)
    if not problems:
        sp = values["setpoint_deg"]
        if values["min_slew_deg"] > sp[1] - sp[0]:
            bad("min_slew_deg", f"{values['min_slew_deg']:g} deg is wider than the setpoint range")
        top = max(abs(x) for x in values["torque_bias"])
        if values["torque_bias"] != (0.0, 0.0) and not values["momentum_dump"]:
            bad("momentum_dump", "sustained torques need momentum dumping (true)")
        if values["torque_orbital"][0] > top and top > 0:
            bad("torque_orbital", "its low end exceeds the largest sustained torque")
    if problems:
        raise DiagramError(problems)
    return Envelope(**values, path=path)


def _setpoints(env: Envelope, rng) -> tuple[float, list, list]:
    lo, hi = env.setpoint_deg
    first = float(rng.uniform(lo, hi))
    times, angles, t, last = [], [], 0.0, first
    while True:
        t += float(rng.uniform(*env.dwell_min))
        if t >= env.duration_min:
            break
        new = float(rng.uniform(lo, hi))
        while abs(new - last) < env.min_slew_deg:
            new = float(rng.uniform(lo, hi))
        times.append(round(t, 1))
        angles.append(round(new, 3))
        last = new
    return round(first, 3), times, angles


def sample(env: Envelope, n: int, seed: int = 0, axes=None) -> list[Conditions]:
    """``n`` healthy axis conditions drawn uniformly from the envelope (numpy Generator
    ``seed``); axes cycle through ``axes`` (default the envelope's) so a batch covers
    every wheel."""
    rng = np.random.default_rng(seed)
    axes = tuple(axes or env.axes)
    out = []
    top = max(abs(x) for x in env.torque_bias)
    for i in range(n):
        first, times, angles = _setpoints(env, rng)
        speed = float(rng.uniform(*env.wheel_speed)) * (1.0 if rng.random() < 0.5 else -1.0)
        bias = float(rng.uniform(*env.torque_bias))
        amp_hi = min(env.torque_orbital[1], max(top - abs(bias), env.torque_orbital[0]))
        amplitude = float(rng.uniform(env.torque_orbital[0], amp_hi))
        out.append(Conditions(
            axis=axes[i % len(axes)], setpoint_deg=first, changes_min=tuple(times),
            changes_deg=tuple(angles), omega0=round(speed, 3),
            temperature_c=round(float(rng.uniform(*env.temperature_c)), 2), bias=bias,
            amplitude=amplitude, phase=float(rng.uniform(0.0, 2 * np.pi)),
            sigma_factor=float(rng.uniform(*env.sigma_factor)),
            momentum_dump=env.momentum_dump))
    return out
