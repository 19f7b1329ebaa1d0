"""What an ATDNN observer reads: its exogenous input signals, built from the telemetry.

Three kinds, recorded in every model file (``ATDNNModel.exo_input``):

* ``command``: the 6-s averaged torque command voltage u [V], as in the thesis.
* ``referenced`` (beyond the thesis): u minus the friction trim at the wheel speed,
  u − sgn(ω̄)·trim(|ω̄|, T) [V] (fdi/plant.py friction_trim_v), with ω̄ the mean speed over
  the same 6-s interval as u (the trapezoid of the sampled speeds at its two ends). Taking
  the speed at the interval's end instead biases the input whenever the wheel accelerates:
  by τ_v·ω̇·3 s, 15 % of the torque under a sustained load (measured on the healthy yaw
  wheel in case 2 of the F1 study, fdi/studies/three_axis.py). In steady state a healthy
  wheel needs exactly its trim, so this input is ~0 at every operating point, and what is
  left is what the network must explain: the dynamic part of the command, and a fault's
  shift of it. The thesis net reads the command level instead, whose trim moves with the
  wheel speed and the bearing temperature (reference atdnn.md 2.5, docs/atdnn.md). The
  bearing temperature T [degC] is taken as telemetered; unknown, it biases the input by
  the trim change (0.16-0.21 V between 0 and 40 degC).
* ``speed``: u and the measured wheel speed ω [rad/s] as a second exogenous channel.

The same function serves training (fdi/scenarios/datasets.py) and offline recall
(acsflow/fdi_commands/main.py); in a diagram the ``TrimReference`` block
(fdi/observers/reference.py)
computes the referenced command in front of the ATDNNObserver block.
"""

from __future__ import annotations

import numpy as np

from acsflow.fdi.plant import friction_trim_v

KINDS = {"command": 0, "referenced": 0, "speed": 1}
"""Input kind -> number of extra exogenous channels besides the first (ATDNNModel.n_extra)."""


def check(kind: str) -> str:
    if kind not in KINDS:
        raise ValueError(f"unknown observer input {kind!r} (choose from {', '.join(KINDS)})")
    return kind


def interval_mean(speed) -> np.ndarray:
    """Mean of a sampled signal over each sampling interval (trapezoid of its two ends),
    time on the last axis; the first sample, which has no interval before it, stays."""
    speed = np.asarray(speed, dtype=float)
    out = speed.copy()
    out[..., 1:] = 0.5 * (speed[..., 1:] + speed[..., :-1])
    return out


def referenced(command, speed, temperature_c=23.0) -> np.ndarray:
    """u − sgn(ω̄)·trim(|ω̄|, T) [V], elementwise: ``speed`` is the interval's mean speed ω̄
    (:func:`interval_mean` of sampled speeds), as the TrimReference block reads it."""
    speed = np.asarray(speed, dtype=float)
    trim = np.sign(speed) * friction_trim_v(np.abs(speed), temperature_c)
    return np.asarray(command, dtype=float) - trim


def exo(kind: str, command, speed, temperature_c=23.0) -> np.ndarray:
    """The exogenous input records (..., E) of ``kind`` from command [V] and sampled speed
    [rad/s] records of equal shape, time on the last axis; ``temperature_c`` broadcasts
    against their leading axes."""
    check(kind)
    command = np.asarray(command, dtype=float)
    if kind == "command":
        cols = [command]
    elif kind == "referenced":
        t = np.asarray(temperature_c, dtype=float)
        t = t.reshape(t.shape + (1,) * (command.ndim - t.ndim))
        cols = [referenced(command, interval_mean(speed), t)]
    else:
        cols = [command, np.asarray(speed, dtype=float)]
    return np.stack(cols, axis=-1)
