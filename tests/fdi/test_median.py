"""The median-filter baseline chain (detectors/baseline_median.yaml, MovingMedian): added as
its block, its diagram and its DetectorSpec line."""

import os

import numpy as np

from acsflow.fdi.observers.detectors import MODELS_DIR, SPEC, Detector, known
from acsflow.fdi.studies import replays


def _telemetry(command):
    ones = np.ones_like(command)
    return {"command": command, "clipped": command, "torque": 0.0 * ones,
            "speed": 25.0 * ones, "mean_speed": 25.0 * ones, "setpoint": 0.0 * ones}


def test_the_chain_is_the_baseline_through_a_5_sample_median():
    """Replayed on the same telemetry, baseline_median's residual is the numpy median of
    the baseline's over the last 5 samples (those seen at the start): a 1-V spike in one
    6-s sample leaves no trace, a step passes after 3 samples."""
    rng = np.random.default_rng(3)
    command = 2.105 + 0.01 * rng.standard_normal((2, 40))
    command[0, 10] += 1.0   # one outlying sample
    command[1, 20:] += 0.5  # a step
    tele = _telemetry(command)
    raw = replays.detector("baseline", "yaw", tele, 23.0)["residual"]
    curves = os.path.join(MODELS_DIR, "yaw_baseline_thresholds.npz")
    got = replays.detector("baseline_median", "yaw", tele, 23.0, curves=curves)["residual"]
    want = np.array([[np.median(r[max(0, k - 4):k + 1]) for k in range(r.size)] for r in raw])
    np.testing.assert_array_equal(got, want)
    assert np.abs(got[0, 8:15]).max() < 0.05 < raw[0, 10]
    assert got[1, 21] < 0.25 < got[1, 22]  # the median of 5 follows a step at its 3rd sample


def test_the_spec_line_makes_it_a_detector_of_every_slot():
    spec = SPEC["baseline_median"]
    assert os.path.isfile(spec.file) and spec.trained is None and not spec.committed
    assert known("baseline_median") and known("atdnn&baseline_median")
    over = Detector(spec).overrides("yaw", "c.npz")
    assert over["detector"] == spec.file and over["model"] == "none"
