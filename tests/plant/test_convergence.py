"""Halving the base step (0.01 -> 0.005 s) changes the 6-s sampled reaction torque
(torque_avg of diagrams/axis.yaml, +5 deg step) by less than 1 % of its range."""

from __future__ import annotations

import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks"))
from convergence import torque_avg  # noqa: E402


def test_torque_avg_converged_at_10_ms():
    coarse, fine = torque_avg(0.01, 42.0), torque_avg(0.005, 42.0)
    span = np.ptp(fine)
    diff = np.max(np.abs(coarse - fine)) / span
    print(f"torque_avg range {span:.3e} N*m, max change {100 * diff:.4f} % of range")
    assert diff < 0.01
