"""PhysicsWheelObserver: the healthy wheel's law in a block, its gain against the closed
form k_t·G_d over the envelope (in the block, and in its detector diagram replayed), the
set-membership residuals (unknown temperature, standstill, reversal), its model file."""

import os

import numpy as np
import pytest

from acsflow.blocks.wheel import friction_torque, friction_trim
from acsflow.fdi.observers import physics
from acsflow.fdi.observers.physics import PhysicsWheelObserver
from acsflow.fdi.studies import envelope_detectors
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.manifest import REPO

KT, GD = 0.029, 0.19
KG = KT * GD  # N*m/V, the closed form the gain is measured against
MODEL = physics.read_model(os.path.join(REPO, "models", "physics.npz"))


def _run(command, torque, speed, mean_speed=None, **pars):
    """Residuals and estimates of the block over a sequence of 6-s samples (``mean_speed``
    the tachometer's, default the trapezoid of the end speeds)."""
    h = BlockHarness(PhysicsWheelObserver, **{**MODEL, **pars})
    speed = np.asarray(speed, float)
    if mean_speed is None:
        mean_speed = 0.5 * (speed + np.concatenate([speed[:1], speed[:-1]]))
    x, r, e = h.initial_state(), [], []
    for k, (u, tau, w, m) in enumerate(zip(command, torque, speed, mean_speed, strict=True)):
        out = h.outputs(6.0 * k, x, command=u, torque=tau, speed=w, mean_speed=m)
        r.append(float(np.ravel(out["residual"])[0]))
        e.append(float(np.ravel(out["estimate"])[0]))
        x = h.update(6.0 * k, x, command=u, torque=tau, speed=w, mean_speed=m)
    return np.array(r), np.array(e)


def test_mean_speed_telemetry_removes_the_limit_cycle_error():
    """A healthy wheel whose speed is far from linear within each 6-s sample (a limit
    cycle: a 90-s sine of ±30 rad/s about −31 rad/s, never crossing 0): its 6-s averaged
    torque is −k_t·G_d·ū + τ_v·ω̄ + τ_c·sgn ω exactly. With the tachometer's mean ω̄ the
    residual is 0 to rounding; with the trapezoid of the end samples it is τ_v·(ω̄ − ω_trap),
    the isolation error of docs/envelope.md."""
    fine = np.linspace(0.0, 600.0, 600 * 200 + 1)
    w = -31.0 + 30.0 * np.sin(2 * np.pi * fine / 90.0)
    ends = w[::1200]
    mean = np.array([0.0] + [w[i:i + 1201].mean() for i in range(0, len(w) - 1, 1200)])
    mean[0] = ends[0]
    u = np.full(ends.shape, 2.0)
    tau = -KG * u + friction_torque(mean, 23.0, 0.002, 0.01)   # sgn ω = −1 throughout
    law = {"c_tau": [0.0, 0.0], "c_u": [0.0, 0.0]}
    known, _ = _run(u, tau, ends, mean, mean_speed_known=True, **law)
    trapezoid, _ = _run(u, tau, ends, mean, mean_speed_known=False, **law)
    tau_v = 0.01 * (0.049 - 0.0002 * 53.0)
    trap = 0.5 * (ends + np.concatenate([ends[:1], ends[:-1]]))
    assert np.max(np.abs(known[1:])) < 1e-12
    np.testing.assert_allclose(trapezoid[1:], tau_v * (mean - trap)[1:], atol=1e-12)
    assert np.max(np.abs(trapezoid)) > 1e-4   # of the order of the CUSUM band, ±2e-4 N·m


@pytest.mark.parametrize("speed", [-60.0, -25.0, -5.0, 5.0, 25.0, 60.0])
@pytest.mark.parametrize("temperature_c", [0.0, 23.0, 40.0])
def test_steady_gain_is_kt_gd_over_the_envelope(speed, temperature_c):
    """A sustained load L (±1e-4 N·m, the envelope's) held on a healthy wheel: the command
    is the trim plus L/(k_t·G_d); the block's steady estimate must be −L within 5 %."""
    for load in (-1e-4, -2e-5, 2e-5, 1e-4):
        n = 30
        u = np.full(n, friction_trim(speed, temperature_c, 0.002, 0.01, KT, GD) + load / KG)
        _, est = _run(u, np.full(n, -load), np.full(n, speed), temperature_c=temperature_c)
        gain = est[-1] / -load
        assert abs(gain - 1.0) < 0.05, (speed, temperature_c, load, gain)


def test_the_thesis_atdnn_gain_is_far_from_it():
    """The committed thesis ATDNN (models/AXIS.npz) under the same sustained loads: its
    gain is what the issue measured (0.1-0.5), the physics observer's is 1."""
    atdnn = envelope_detectors.steady_gain("atdnn", "yaw", samples=400)
    ours = envelope_detectors.steady_gain("physics")
    assert np.all(np.abs(ours - 1.0) < 0.05)
    assert atdnn.max() < 0.6


def test_unknown_temperature_is_set_membership():
    """T unknown: a healthy wheel at 0 or 40 degC leaves no residual, whatever the nominal
    temperature; a fault (extra command of 1.2 V, 8 -> 3 V's size) still shows, reduced by
    τ_v's spread over 0-40 degC times the speed."""
    speed = 25.0
    for temp in (0.0, 40.0):
        u = np.full(5, friction_trim(speed, temp, 0.002, 0.01, KT, GD))
        r_known_wrong, _ = _run(u, np.zeros(5), np.full(5, speed), temperature_c=23.0)
        r_unknown, _ = _run(u, np.zeros(5), np.full(5, speed), temperature_known=False)
        assert abs(r_known_wrong[-1]) > 5e-4  # 23 degC assumed: a fault-sized residual
        assert r_unknown[-1] == 0.0
    u = np.full(5, friction_trim(speed, 23.0, 0.002, 0.01, KT, GD) + 1.2)
    r_unknown, _ = _run(u, np.zeros(5), np.full(5, speed), temperature_known=False)
    # the nearest healthy torque is the coldest one's: τ_v(0) − τ_v(23) = 0.0002·23·1e-2
    np.testing.assert_allclose(r_unknown[-1], 1.2 * KG - 0.0002 * 23.0 * 0.01 * speed,
                               rtol=1e-9)


def test_standstill_band_leaves_coulomb_torque_unknown():
    """A wheel chattering at ~0 rad/s: any Coulomb torque in ±τ_c is healthy there."""
    speed = np.array([1e-3, 2e-3, -1e-3, 5e-4])
    for coulomb in (-0.0019, 0.0, 0.0015):
        torque = -KG * 0.1 + coulomb + np.zeros(4)
        r, _ = _run(np.full(4, 0.1), torque, speed)
        assert np.all(np.abs(r) < 1e-12)
    r, _ = _run(np.full(4, 0.1), -KG * 0.1 + 0.003 + np.zeros(4), speed)
    np.testing.assert_allclose(r, 0.001, atol=1e-6)


def test_reversal_band_leaves_coulomb_torque_unknown_where_the_wheel_turns():
    """A healthy wheel that turns round at 0 inside a sample (a triangle −30 -> +6 -> −30
    rad/s over 18 s, ends −30, −6, −6, −30): in the middle sample the ends say sgn ω = −1
    but half of it spins positive, mean(sgn ω) = 0. Without the reversal band the residual
    there is the ramp's error τ_c·(0 − (−1)) = τ_c; with it, 0 (and ``valid`` 0 there, 1
    elsewhere). A wheel held at 0 rad/s by a fault (no torque for a 2-V command) still
    shows: its residual is k_t·G_d·2 V − τ_c."""
    tau_c = 0.002
    ends = np.array([-30.0, -6.0, -6.0, -30.0])
    mean = np.array([-30.0, -18.0, 0.0, -18.0])            # exact means of the triangle
    sign = np.array([-1.0, -1.0, 0.0, -1.0])               # exact mean of sgn ω per sample
    u = np.full(4, 2.0)
    tau = -KG * u + friction_torque(mean, 23.0, 0.0, 0.01) + tau_c * sign
    law = {"c_tau": [0.0, 0.0], "c_u": [0.0, 0.0], "mean_speed_known": True}
    off, _ = _run(u, tau, ends, mean, **law)
    np.testing.assert_allclose(off, [0.0, 0.0, tau_c, 0.0], atol=1e-12)
    on, _ = _run(u, tau, ends, mean, reversal_speed=2.0, **law)
    assert np.max(np.abs(on)) < 1e-12
    h = BlockHarness(PhysicsWheelObserver, **{**law, "reversal_speed": 2.0})
    x = h.update(0.0, h.initial_state(), command=2.0, torque=tau[0], speed=-30.0,
                 mean_speed=-30.0)
    valid = [float(np.ravel(h.outputs(6.0, x, command=2.0, torque=tau[k], speed=ends[k],
                                      mean_speed=mean[k])["valid"])[0]) for k in (1, 2)]
    assert valid == [1.0, 0.0]
    stuck, _ = _run(u, np.zeros(4), np.zeros(4), np.zeros(4), reversal_speed=2.0, **law)
    np.testing.assert_allclose(stuck[1:], KG * 2.0 - tau_c, rtol=1e-12)


def test_model_file_errors_are_one_line(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, c_tau=np.zeros(3), c_u=np.zeros(2),
             _manifest=np.array('{"format": "acsflow-physics-observer/1"}'))
    with pytest.raises(ValueError, match=r"bad\.npz: c_tau and c_u must be 2") as e:
        physics.read_model(str(bad))
    assert "\n" not in str(e.value)
    other = tmp_path / "other.npz"
    np.savez(other, x=np.zeros(2))
    with pytest.raises(ValueError, match=r"other\.npz: not a physics-observer model"):
        physics.read_model(str(other))
