"""The bank of detectors: range selection by the commanded attitude, per-sample bands."""

import numpy as np

from acsflow.fdi import bank
from acsflow.fdi.thresholds import Thresholds


def _flat(half):
    n = 3001
    return Thresholds(np.arange(n) * 0.1, np.zeros(n), np.full(n, half / 5.0), 5.0, -5.0, 1)


def test_index_picks_the_range_of_the_setpoint_magnitude():
    b = bank.Bank(bank.RANGES, (_flat(1), _flat(2), _flat(3)))
    deg = np.array([0.0, 9.99, 10.0, 15.0, -15.0, 20.0, 29.0, 45.0])
    np.testing.assert_array_equal(b.index(np.radians(deg)), [0, 0, 1, 1, 1, 2, 2, 2])


def test_decide_applies_the_band_of_the_current_range():
    # residual 1.5 for 60 min: outside the 0-10 band (+-1), inside the 10-20 one (+-2)
    b = bank.Bank(bank.RANGES, (_flat(1), _flat(2), _flat(3)))
    t = np.arange(1, 601) * 0.1
    r = np.full((2, 600), 1.5)
    sp = np.radians(np.array([[5.0] * 600, [15.0] * 600]))
    dec = b.decide(r, sp, t)
    assert dec.flag[0].any() and not dec.outside[1].any()


def test_range_setpoints_and_cases():
    assert bank.setpoints(10.0, 20.0) == tuple(np.arange(12.5, 17.51, 0.5))
    cases = bank.design_cases("yaw", 20.0, 30.0)
    assert {c["setpoint_deg"] for c in cases} == set(bank.setpoints(20.0, 30.0))
    assert bank.check_cases("yaw", 0.0, 10.0) == __import__(
        "acsflow.fdi.study", fromlist=["x"]).check_cases("yaw")  # the study's own runs
