"""PhysicsWheelObserver: the healthy wheel's law in a block, its gain against the closed
form k_t·G_d over the envelope (in the block, and in its detector diagram replayed), the
set-membership residuals (unknown temperature, standstill), its model file."""

import os

import numpy as np
import pytest

from acsflow.blocks.wheel import friction_trim
from acsflow.fdi.observers import physics
from acsflow.fdi.observers.physics import PhysicsWheelObserver
from acsflow.fdi.studies import envelope_scores
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.manifest import REPO

KT, GD = 0.029, 0.19
KG = KT * GD  # N*m/V, the closed form the gain is measured against
MODEL = physics.read_model(os.path.join(REPO, "models", "physics.npz"))


def _run(command, torque, speed, **pars):
    """Residuals and estimates of the block over a sequence of 6-s samples."""
    h = BlockHarness(PhysicsWheelObserver, **{**MODEL, **pars})
    x, r, e = h.initial_state(), [], []
    for k, (u, tau, w) in enumerate(zip(command, torque, speed, strict=True)):
        out = h.outputs(6.0 * k, x, command=u, torque=tau, speed=w)
        r.append(float(np.ravel(out["residual"])[0]))
        e.append(float(np.ravel(out["estimate"])[0]))
        x = h.update(6.0 * k, x, command=u, torque=tau, speed=w)
    return np.array(r), np.array(e)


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
    atdnn = envelope_scores.steady_gain("atdnn", "yaw", samples=400)
    ours = envelope_scores.steady_gain("physics")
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
