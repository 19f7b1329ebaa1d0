"""The rival residual generators (fdi/rivals.py): linear wheel model and GRU observer."""

import numpy as np
import pytest

from acsflow.fdi import gru as gru_rival
from acsflow.fdi import inputs, plant, rivals
from acsflow.fdi.datasets import Records
from acsflow.fdi.sweep import Sweep

# Table 2.2 and eq 2.21 at 23 degC, written out independently of the block defaults
GD, KT, WD, J = 0.19, 0.029, 2000.0, 0.0077
TV = (0.049 - 0.0002 * 53.0) * 1e-2
POLE = WD + TV / J  # 1/s
GAIN = -GD * KT * J * WD / (J * WD + TV)  # N*m/V, tau_z/u_r at DC
T = 6.0


def sweep(command, torque, speed, temps):
    return Sweep(np.arange(1, command.shape[1] + 1) * T,
                 {"axis/command_avg.y": command, "axis/torque_avg.y": torque,
                  "axis/wheel.speed": speed},
                 [{"temperature_c": float(t)} for t in temps], T)


def averaged_lag(ur):
    """Closed form: 6-s means of y' = POLE·(GAIN·u_r − y), u_r held over each sample."""
    e, m = np.exp(-POLE * T), (1.0 - np.exp(-POLE * T)) / (POLE * T)
    y, out = np.zeros(ur.shape[0]), []
    for k in range(ur.shape[1]):
        ss = GAIN * ur[:, k]
        out.append(ss + (y - ss) * m)
        y = ss + (y - ss) * e
    return np.stack(out, 1)


def test_linear_model_matches_the_closed_form():
    obs = rivals.LinearObserver()
    sys = obs.system()
    assert np.allclose(sys.poles(), [-POLE], rtol=1e-9)
    assert sys.dcgain() == pytest.approx(GAIN, rel=1e-9)
    assert GAIN == pytest.approx(-0.00551, rel=1e-3)  # the command scale factor, Table 2.2
    step = obs.estimate(np.ones((1, 3)), T)[0]
    first = GAIN * (1.0 - (1.0 - np.exp(-POLE * T)) / (POLE * T))
    assert np.allclose(step, [first, GAIN, GAIN], rtol=1e-9, atol=0)


def test_linear_residual_zero_on_its_own_model_and_shifted_by_an_offset():
    rng = np.random.default_rng(3)
    B, n = 2, 40
    speed = 25.0 + np.cumsum(rng.normal(0.0, 0.3, (B, n)), 1)
    temps = np.array([0.0, 40.0])
    ur = np.repeat(rng.uniform(-1.5, 1.5, (B, n // 4)), 4, axis=1)  # inside ±5 V +1
    ur[:, :3] = 0.0  # trimmed start
    mean = inputs.interval_mean(speed)  # the trim belongs to each interval's mean speed
    command = ur + plant.friction_trim_v(mean, temps[:, None])  # speed > 0
    torque = averaged_lag(ur)
    obs = rivals.LinearObserver()
    assert np.max(np.abs(obs.residual(sweep(command, torque, speed, temps)))) < 1e-12
    shifted = obs.residual(sweep(command + 1.0, torque, speed, temps))  # +1 V command offset
    assert np.allclose(shifted, -GAIN, rtol=1e-3)  # +5.51e-3 N*m from the first sample on


def lag_records(seed, B=4, n=200, a=0.7):
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.uniform(-1.0, 1.0, (B, n // 10)), 10, axis=1)
    y = np.zeros_like(u)
    for k in range(n):
        y[:, k] = a * (y[:, k - 1] if k else u[:, 0]) + (1 - a) * u[:, k]
    z = np.zeros_like(u)  # zero speed: sgn(0) = 0, so the referenced command is u itself
    return Records(u, 0.002 * y, z, z, [{}] * B, T)


@pytest.fixture(scope="module")
def gru():
    return gru_rival.train_gru(lag_records(0), seed=1, iters=300, lr=3e-2, window=40, warmup=10)


def test_gru_learns_a_first_order_lag(gru):
    test = lag_records(5)  # unseen sequences
    err = gru.estimate(test.command) - test.torque
    assert np.sqrt(np.mean(err**2)) < 0.05 * np.std(test.torque)
    assert gru.meta["train_mse"] < 5e-4 and gru.hidden == 8


def test_gru_save_load_round_trip_is_exact(gru, tmp_path):
    path = gru_rival.save_gru(gru, tmp_path / "gru.npz")
    back = gru_rival.load_gru(path)
    assert (back.name, back.warmup, back.meta) == (gru.name, gru.warmup, gru.meta)
    for k in gru_rival.GRU_ARRAYS:
        assert np.array_equal(back.arrays[k], gru.arrays[k])
    rec = lag_records(7, B=2)
    sw = sweep(rec.command, rec.torque, rec.speed, [23.0, 23.0])
    assert np.array_equal(back.residual(sw), gru.residual(sw))
    assert np.array_equal(gru.residual(sw), rec.torque - gru.estimate(rec.command))


def test_gru_truncated_file_is_refused(gru, tmp_path):
    path = gru_rival.save_gru(gru, tmp_path / "gru.npz")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="not a readable GRU observer file") as err:
        gru_rival.load_gru(path)
    assert "\n" not in str(err.value) and str(path) in str(err.value)


def test_detectors_by_name_and_the_steady_state_gain():
    from acsflow.fdi.detectors import detector, steady_gain

    linear = detector("linear", "yaw", "models")
    # the linear wheel model under a sustained command above the trim: the healthy wheel's
    # torque, k_t*G_d per volt times J*w_d/(J*w_d + tau_v) (its DC gain, GAIN) = 0.999975
    np.testing.assert_allclose(steady_gain(linear), GAIN / -0.029 / 0.19, rtol=1e-9)
    assert abs(steady_gain(linear)[0] - 1.0) < 1e-4
    assert detector("atdnn", "yaw", "models").model.exo_input == "referenced"
    with pytest.raises(ValueError, match=r"unknown detector 'kalman' \(choose from atdnn, "):
        detector("kalman", "yaw", "models")


def test_a_confirmed_pair_by_name():
    import argparse

    from acsflow.fdi.detectors import Confirmed, detector
    from acsflow.fdi_commands.threeaxis import detector_name

    pair = detector("atdnn&linear", "yaw", "models")
    assert isinstance(pair, Confirmed) and pair.name == "yaw&linear"
    assert detector_name("atdnn&linear") == "atdnn&linear"
    with pytest.raises(argparse.ArgumentTypeError, match="unknown detector 'atdnn&kalman'"):
        detector_name("atdnn&kalman")


def test_linear_model_reads_the_average_of_the_clipped_command_when_logged():
    # a sample whose command spent half its 6 s at 9 V and half at -1 V: its average is 4 V
    # but the wheel's +-5 V clip passed 5 V and -1 V, i.e. 2 V on average; clipping the
    # average instead (4 V, inside the clip) misreads it by 2 V
    speed = np.full((1, 12), 25.0)
    trim = plant.friction_trim_v(25.0)
    command = np.full((1, 12), trim)
    clipped = command.copy()
    command[0, 6:] = 4.0  # the unclipped average
    clipped[0, 6:] = 2.0  # as the clip passed it
    torque = averaged_lag(clipped - trim)
    obs = rivals.LinearObserver()
    exact = obs.residual_of(command, torque, speed, 23.0, T, clipped=clipped)
    assert np.max(np.abs(exact)) < 1e-12
    guessed = obs.residual_of(command, torque, speed, 23.0, T)
    assert np.allclose(guessed[0, 7:], -2.0 * GAIN, rtol=1e-3)  # 2 V misread: +1.1e-2 N*m
