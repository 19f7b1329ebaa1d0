"""The bank of detectors: one range of setpoints per set of threshold curves."""

import numpy as np

from acsflow.fdi.studies import bank


def test_range_setpoints_and_cases():
    assert bank.setpoints(10.0, 20.0) == tuple(np.arange(12.5, 17.51, 0.5))
    cases = bank.design_cases("yaw", 20.0, 30.0)
    assert {c.axes[0].setpoint_deg for c in cases} == set(bank.setpoints(20.0, 30.0))
    assert bank.check_cases("yaw", 0.0, 10.0) == __import__(
        "acsflow.fdi.studies.one_axis", fromlist=["x"]).check_cases("yaw")  # the study's own runs
