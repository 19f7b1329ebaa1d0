"""Initial conditions: the PID's friction trim is derived inside the diagram from each wheel's
initial speed (any sign, near zero too) and bearing temperature, so an override is right by
construction (it was a hand-copied 2.105 V before: --set omega0=20 kept the 25-rad/s trim)."""

from __future__ import annotations

import os

import numpy as np
import pytest
from plant_helpers import DIAGRAMS, GD, KT, run_diagram

from acsflow.blocks.wheel import friction_torque

CASES = [(20.0, 23.0, {}), (-25.0, 23.0, {}), (0.5, 40.0, {}),
         (20.0, 23.0, {"wheel/trim.omega0": 25.0})]  # the old bug: the 25-rad/s trim at 20


@pytest.fixture(scope="module")
def held():
    scen = [{"omega0": w, "temperature_c": temp, "setpoint_deg": 0.0, "log_s": 0.1, "seed": 3,
             **extra} for w, temp, extra in CASES]
    return run_diagram(os.path.join(DIAGRAMS, "axis.yaml"), scen, duration=60.0)


def test_the_loop_starts_at_its_wheels_trim(held):
    for b, (w, temp, _) in enumerate(CASES[:3]):
        trim = friction_torque(w, temp, 0.002, 0.01) / (KT * GD)
        assert held["pid.command"][0, b] == pytest.approx(trim, rel=1e-12)
    assert held["pid.command"][0, 0] == pytest.approx(1.757, abs=1e-3)  # README: 20 rad/s


def test_a_held_body_keeps_its_wheel_speed_and_attitude(held):
    """Setpoint 0: the derived trim holds wheel and body from t = 0 (only the disturbance's
    random walk moves them); the 25-rad/s trim at 20 rad/s kicks the body off."""
    err = np.degrees(np.max(np.abs(held["body.angle"]), axis=0))
    dw = np.max(np.abs(held["wheel.speed"] - held["wheel.speed"][0]), axis=0)
    for b, (w, _, _) in enumerate(CASES[:3]):
        assert held["wheel.speed"][0, b] == w
        assert dw[b] < 0.05, (w, dw[b])
        assert err[b] < 2e-3, (w, err[b])
    assert err[3] > 20 * err[:3].max()  # the hand-copied trim
