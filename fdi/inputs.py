"""What an ATDNN observer reads: its exogenous input signals, built from the telemetry.

Three kinds, recorded in every model file (``ATDNNModel.exo_input``):

* ``command``: the 6-s averaged torque command voltage u [V], as in the thesis.
* ``referenced`` (beyond the thesis): u minus the friction trim at the measured wheel speed,
  u − sgn(ω)·trim(|ω|, T) [V] (fdi/plant.py friction_trim_v). In steady state a healthy
  wheel needs exactly its trim, so this input is ~0 at every operating point, and what is
  left is what the network must explain: the dynamic part of the command, and a fault's
  shift of it. The thesis net reads the command level instead, whose trim moves with the
  wheel speed and the bearing temperature (reference atdnn.md 2.5, docs/atdnn.md). The
  bearing temperature T [degC] is taken as telemetered; unknown, it biases the input by
  the trim change (0.16-0.21 V between 0 and 40 degC).
* ``speed``: u and the measured wheel speed ω [rad/s] as a second exogenous channel.

The same function serves training (fdi/datasets.py) and offline recall (fdi/cli.py,
fdi/evaluate.py); in a diagram the ``TrimReference`` block (fdi/reference.py) computes the
referenced command in front of the ATDNNObserver block.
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


def referenced(command, speed, temperature_c=23.0) -> np.ndarray:
    """u − sgn(ω)·trim(|ω|, T) [V], elementwise."""
    speed = np.asarray(speed, dtype=float)
    trim = np.sign(speed) * friction_trim_v(np.abs(speed), temperature_c)
    return np.asarray(command, dtype=float) - trim


def exo(kind: str, command, speed, temperature_c=23.0) -> np.ndarray:
    """The exogenous input records (..., E) of ``kind`` from command [V] and speed [rad/s]
    records of equal shape; ``temperature_c`` broadcasts against their leading axes."""
    check(kind)
    command = np.asarray(command, dtype=float)
    if kind == "command":
        cols = [command]
    elif kind == "referenced":
        t = np.asarray(temperature_c, dtype=float)
        t = t.reshape(t.shape + (1,) * (command.ndim - t.ndim))
        cols = [referenced(command, speed, t)]
    else:
        cols = [command, np.asarray(speed, dtype=float)]
    return np.stack(cols, axis=-1)
