"""Tests of the attitude summary of three-axis runs (fdi/studies/attitude.py)."""

from __future__ import annotations

import numpy as np
import pytest

from acsflow.fdi.studies.attitude import LOST_DEG, error_deg, stretches, summarise
from acsflow.fdi.vocabulary import Fault


def test_error_wraps_to_the_shortest_angle():
    got = error_deg(np.radians([179.0, -179.0, 370.0, 5.0]), np.radians([-179.0, 179.0, 0.0, 7.0]))
    np.testing.assert_allclose(got, [-2.0, 2.0, 10.0, -2.0], atol=1e-9)


def test_stretches_open_and_closed():
    t = np.arange(10.0)
    above = np.array([0, 1, 1, 0, 0, 1, 0, 0, 1, 1], bool)
    assert stretches(t, above) == [(1.0, 3.0), (5.0, 6.0), (8.0, None)]
    assert stretches(t, above, merge_min=2.5) == [(1.0, None)]  # gaps of 2 min
    assert stretches(t, above, merge_min=2.0) == [(1.0, 3.0), (5.0, 6.0), (8.0, None)]


def _record(dt=0.1):
    """3 axes, 300 min: yaw drifts to 40 deg during a fault at 100-150 min and comes back
    exponentially (time constant 5 min) after it; roll takes a 2-deg bump (compensable
    margin exceeded but below the loss limit); pitch is healthy and still."""
    t = np.arange(0.0, 300.0 + dt / 2, dt)
    sp = np.radians(np.full((t.size, 3), 5.0))
    err = np.zeros((t.size, 3))
    on = (t >= 100) & (t < 150)
    err[on, 2] = 40.0 * (t[on] - 100) / 50
    after = t >= 150
    err[after, 2] = 40.0 * np.exp(-(t[after] - 150) / 5.0)
    err[(t >= 200) & (t < 210), 0] = 2.0
    step = t >= 260  # a 3-deg setpoint step inside the second fault, followed in 10 min
    sp[step, 2] += np.radians(3.0)
    err[step, 2] = -3.0 * np.maximum(1.0 - (t[step] - 260) / 10.0, 0.0)
    return t, sp + np.radians(err), sp


def test_summary_of_a_lost_and_recovered_axis():
    t, angle, sp = _record()
    faults = [Fault("yaw", "current", 0.3, 100.0, 150.0), Fault("yaw", "vbus", 5.0, 250.0, 280.0),
              Fault("yaw", "vbus", 6.0, 120.0, 140.0)]  # inside the first: its 32 deg are its
    s = summarise(t, angle, sp, faults)
    assert s.max_error_deg["yaw"] == pytest.approx(40.0, abs=0.1)
    assert s.max_error_deg["roll"] == pytest.approx(2.0) and s.max_error_deg["pitch"] == 0.0
    # above 10 deg from 112.5 min (ramp) until 40 exp(-x/5) = 10: x = 5 ln 4 = 6.93 min
    (start, end), = s.lost["yaw"]
    assert start == pytest.approx(112.5 + 0.1, abs=0.11)
    assert end == pytest.approx(150.0 + 5.0 * np.log(4.0), abs=0.11)
    assert s.lost["roll"] == [] and s.lost_on_healthy(("yaw",)) == 0
    assert s.lost_on_healthy(("roll",)) == 1 and LOST_DEG == 10.0
    hard, soft, later = s.faults
    # back within 0.1 deg at x = 5 ln 400 = 29.96 min, and it stays there
    assert not hard.compensable and hard.recovery_min == pytest.approx(5 * np.log(400), abs=0.11)
    assert soft.compensable and soft.recovery_min is None  # its 3-deg step is the setpoint's
    assert later.compensable and later.max_error_deg == 0.0
    assert any("not recovered" not in line and "current 1 -> 0.3 A" in line
               for line in s.lines(("yaw",)))


def test_unrecovered_fault_says_so():
    t, angle, sp = _record()
    angle[t >= 150, 2] = sp[t >= 150, 2] + np.radians(30.0)  # never comes back
    s = summarise(t, angle, sp, [Fault("yaw", "current", 0.3, 100.0, 150.0)])
    assert s.faults[0].recovery_min is None and not s.faults[0].compensable
    assert s.lost["yaw"][0][1] is None
    assert any("not recovered" in line for line in s.lines(("yaw",)))
