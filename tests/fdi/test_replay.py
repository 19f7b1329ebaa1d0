"""A detector replayed on a closed-loop run's logged telemetry gives its in-loop outputs bit
for bit (acsflow.api.replay, blocks/playback.py FromRecords), and replay's bad inputs."""

import json
import os

import numpy as np
import pytest

import acsflow.api as af
from acsflow.fdi.decision.thresholds import Thresholds
from acsflow.runtime.manifest import REPO

FDI = os.path.join(REPO, "diagrams", "fdi")
TELEMETRY = {"command": "command_avg", "clipped": "clipped_avg", "torque": "torque_avg",
             "speed": "wheel_speed", "mean_speed": "speed_avg", "setpoint": "setpoint"}
"""Detector inport <- diagrams/fdi/axis.yaml's axis outport (its connections)."""
OUTPUTS = ("residual", "filtered", "upper", "lower", "outside", "since_min", "flag",
           "onset_min", "severity")


def _curves(tmp_path) -> str:
    """A 1-min window, a narrow band and a 1-min persistence: flags within a 5-min run."""
    path = str(tmp_path / "curves.npz")
    Thresholds(np.array([0.0, 1.0]), np.zeros(2), np.full(2, 2e-5), 3.0, -3.0, 10,
               persist_min=1.0).save(path)
    return path


def test_a_replayed_detector_gives_its_in_loop_outputs_bit_for_bit(tmp_path):
    """diagrams/fdi/axis.yaml (ATDNN detector) for 5 min at dt = 0.1 s, two setpoints,
    8 -> 3 V from 1 to 3 min, the detector's telemetry logged at its 6-s rate; the
    detector file replayed on it. Both on the interpreted backend."""
    curves, model = _curves(tmp_path), os.path.join(REPO, "models", "yaw.npz")
    detector = os.path.join(FDI, "detectors", "atdnn.yaml")
    loop = tmp_path / "loop.yaml"
    loop.write_text(json.dumps({
        "schema": 1, "diagram": "replay_check",
        "blocks": {"loop": {"type": os.path.join(FDI, "axis.yaml"), "params": {
            "detector": detector, "curves": curves, "model": model,
            "vbus_faults": [[1.0, 3.0, 3.0]], "dt": 0.1}}},
        "simulation": {"dt": 0.1, "duration": 300.0, "integrator": "rk4", "seed": 1},
        "log": {"every": 6.0, "signals": [f"loop/axis.{s}" for s in TELEMETRY.values()]
                + [f"loop/detect.{s}" for s in OUTPUTS]}}))
    r = af.load(str(loop)).batch(**{"loop.setpoint_deg": [5.0, -2.5]}).simulate(
        backend="interpreted")
    tele = {port: r[f"loop/axis.{s}"] for port, s in TELEMETRY.items()}
    got = af.replay(detector, tele, sets={"model": model, "curves": curves},
                    backend="interpreted")
    assert got.time.shape == r.time.shape and np.array_equal(got.time, r.time)
    for name in OUTPUTS:
        assert np.array_equal(got[name], r[f"loop/detect.{name}"]), name
    flag = got["flag"]
    assert flag.any() and not flag.all()  # the run exercises both outcomes


def test_unread_inports_may_be_left_out_and_constants_play_the_rest():
    """baseline.yaml reads command, speed and setpoint (not clipped, torque)."""
    t = np.arange(5)[:, None] * np.ones((1, 3))
    got = af.replay(os.path.join(FDI, "detectors", "baseline.yaml"),
                    {"command": 2.105 + 0.01 * t, "speed": 25.0 + 0 * t},
                    backend="interpreted")  # setpoint plays its value, 0 rad
    assert got["residual"].shape == (5, 3) and np.all(np.isfinite(got["residual"]))
    np.testing.assert_array_equal(got["residual"][:, 0], got["residual"][:, 2])


@pytest.mark.parametrize(("inputs", "message"), [
    ({"torqe": np.zeros((4, 1))}, "has no inport 'torqe'"),
    ({"torque": np.zeros(4)}, "inputs['torque'] must be (T, B) or (T, B, n), got shape (4,)"),
    ({"torque": np.zeros((4, 2)), "speed": np.zeros((5, 2))},
     "inputs['speed'] has shape (5, 2), the others (T, B) = (4, 2)"),
    ({"torque": np.zeros((1, 2))}, "need at least 2 samples"),
])
def test_bad_replay_inputs_are_one_line(inputs, message):
    with pytest.raises(ValueError) as exc:
        af.replay(os.path.join(FDI, "detectors", "linear.yaml"), inputs, backend="interpreted")
    assert message in str(exc.value) and "\n" not in str(exc.value)
