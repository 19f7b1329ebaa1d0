"""TrimReference: the trim formula, the offline input builder, and a steady healthy wheel;
MovingMedian and the median-filter baseline chain (detectors/baseline_median.yaml)."""

import os

import numpy as np
import pytest

from acsflow.fdi import plant
from acsflow.fdi.observers import inputs
from acsflow.fdi.observers.detectors import MODELS_DIR, SPEC, Detector, known
from acsflow.fdi.observers.reference import TrimReference
from acsflow.fdi.studies import replays
from acsflow.runtime.harness import BlockHarness


def test_trim_at_nominal_point_and_sign():
    h = BlockHarness(TrimReference)
    # tau_v = (0.049 - 0.0002*53)*1e-2 = 3.84e-4; (3.84e-4*25 + 0.002) / (0.029*0.19)
    trim = (3.84e-4 * 25.0 + 0.002) / (0.029 * 0.19)
    assert h.outputs(command=0.0, speed=25.0)["referenced"] == pytest.approx(-trim, rel=1e-12)
    assert h.outputs(command=0.0, speed=-25.0)["referenced"] == pytest.approx(trim, rel=1e-12)
    assert h.outputs(command=3.0, speed=0.0)["referenced"] == 3.0  # sgn(0) = 0: no trim


@pytest.mark.parametrize("temp", [0.0, 23.0, 40.0])
def test_block_equals_offline_builder(temp):
    rng = np.random.default_rng(4)
    u, w = rng.uniform(-5, 5, 50), rng.uniform(-40, 40, 50)
    h = BlockHarness(TrimReference, temperature_c=temp)
    got = np.array([h.outputs(command=a, speed=b)["referenced"] for a, b in zip(u, w, strict=True)])
    np.testing.assert_allclose(got, inputs.referenced(u, w, temp), atol=1e-14)
    np.testing.assert_allclose(inputs.exo("speed", u, w)[:, 1], w)


def test_offline_input_takes_the_trim_at_each_intervals_mean_speed():
    # a wheel accelerating steadily: speed sampled at the interval ends 20, 21, 22 rad/s;
    # the 6-s command average belongs to the interval, so its trim is the one at 20.5, 21.5
    u, w = np.array([2.0, 2.1, 2.2]), np.array([20.0, 21.0, 22.0])
    want = u - plant.friction_trim_v(np.array([20.0, 20.5, 21.5]))
    np.testing.assert_allclose(inputs.exo("referenced", u, w)[:, 0], want, rtol=1e-14)


def test_unknown_input_kind_is_one_line_error():
    with pytest.raises(ValueError, match="unknown observer input 'torque'"):
        inputs.exo("torque", [1.0], [1.0])


def test_referenced_command_is_zero_for_a_steady_healthy_wheel():
    # fault-free setpoint.yaml at 20 and 30 rad/s: once the 5-deg step has settled the
    # command is the trim at the current wheel speed: the referenced command averages to
    # ~0 (measured 4e-5 V; its 6-s samples carry the loop's +-4e-3 V ripple correction),
    # while the raw commands of the two runs differ by the trim change (0.70 V)
    from acsflow.fdi.registry import REGISTRY
    from acsflow.fdi.signals import axis_signals
    from acsflow.runtime.simulator import Simulator, Source

    sets = [{"omega0": w, "vbus_faults": []}
            for w in (20.0, 30.0)]
    res = Simulator(Source("diagrams/setpoint.yaml", REGISTRY, sets, 1800.0)).run()
    sig = axis_signals(res)
    speed = np.asarray(res.signals["axis/wheel.speed"])[1:].T
    ref = inputs.exo("referenced", sig.command, speed)[..., 0]
    late = slice(-50, None)  # the last 5 min
    assert np.max(np.abs(np.mean(ref[:, late], axis=1))) < 2e-4
    assert np.max(np.abs(ref[:, late])) < 1e-2
    assert np.mean(sig.command[1, late]) - np.mean(sig.command[0, late]) > 0.6


def test_referenced_command_explains_a_sustained_load():
    # a healthy wheel under a steady external torque of 5e-5 N*m accelerates steadily
    # (6.5e-3 rad/s^2); its 6-s reaction torque is then -k_t*G_d times the referenced
    # command when the trim is taken at each interval's mean speed (measured: 0.07 % of
    # the load), not at the speed sampled at the interval's end (tau_v*dw/dt*3 s:
    # 15 %)
    from acsflow.fdi.registry import REGISTRY
    from acsflow.fdi.signals import axis_signals
    from acsflow.runtime.simulator import Simulator, Source

    load = 5e-5
    case = {"omega0": 25.0, "vbus_faults": [],
            "axis/disturbance.bias": load}
    res = Simulator(Source("diagrams/setpoint.yaml", REGISTRY, [case], 1800.0)).run()
    sig = axis_signals(res)
    speed = np.asarray(res.signals["axis/wheel.speed"])[1:].T
    k = 0.029 * 0.19
    late = slice(-200, None)  # the last 20 min, the step long settled

    def torque_error(ref):
        return np.mean(sig.torque[0, late] + k * ref[0, late])

    assert abs(torque_error(inputs.exo("referenced", sig.command, speed)[..., 0])) < 0.03 * load
    end_speed = inputs.referenced(sig.command, speed)  # trim at the sampled speed
    assert abs(torque_error(end_speed)) > 0.1 * load


def test_interval_mean_equals_the_offline_trapezoid():
    """IntervalMean from start_s = the first sample equals inputs.interval_mean of the
    records the studies keep (t = 0 dropped)."""
    from acsflow.fdi.observers.inputs import interval_mean
    from acsflow.fdi.observers.reference import IntervalMean
    from acsflow.runtime.harness import BlockHarness

    w = 25.0 + np.cumsum(np.random.default_rng(8).standard_normal(50))
    h = BlockHarness(IntervalMean, start_s=6.0)
    x, got = h.initial_state(), []
    for k, v in enumerate(w):
        got.append(float(np.ravel(h.outputs(6.0 * k, x, u=v)["y"])[0]))
        x = h.update(6.0 * k, x, u=v)
    np.testing.assert_allclose(got[1:], interval_mean(w[1:]), rtol=0, atol=1e-12)


# ----- MovingMedian: the median-filter baseline chain (its block, diagram, spec line) -----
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
