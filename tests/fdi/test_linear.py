"""LinearWheelObserver: the linear wheel model in a diagram, against its closed form."""

import numpy as np
import pytest

from acsflow.blocks.wheel import BearingFriction, MotorTorqueControl, Rotor, viscous_coefficient
from acsflow.fdi.observers.linear import DEFAULT_6S, LinearWheelObserver, averaged_model, system
from acsflow.runtime.harness import BlockHarness

# Table 2.2 and eq 2.21 at 23 degC, written out independently of the block defaults
GD, KT, WD, J = 0.19, 0.029, 2000.0, 0.0077
TV = (0.049 - 0.0002 * 53.0) * 1e-2
POLE = WD + TV / J  # 1/s
GAIN = -GD * KT * J * WD / (J * WD + TV)  # N*m/V, tau_z/u_r at DC
T = 6.0


def averaged_lag(ur):
    """Closed form: 6-s means of y' = POLE·(GAIN·u_r − y), u_r held over each sample."""
    e, m = np.exp(-POLE * T), (1.0 - np.exp(-POLE * T)) / (POLE * T)
    y, out = 0.0, []
    for v in ur:
        ss = GAIN * v
        out.append(ss + (y - ss) * m)
        y = ss + (y - ss) * e
    return np.array(out)


def _run(u, start_s=0.0, **pars):
    h = BlockHarness(LinearWheelObserver, start_s=start_s, **pars)
    x, out = h.initial_state(), []
    for k, v in enumerate(u):
        out.append(float(np.ravel(h.outputs(6.0 * k, x, command=v, torque=0.0)["estimate"])[0]))
        x = h.update(6.0 * k, x, command=v, torque=0.0)
    return np.array(out)


def test_model_is_the_closed_form_lag():
    sys = system()
    assert np.allclose(sys.poles(), [-POLE], rtol=1e-9)
    assert sys.dcgain() == pytest.approx(GAIN, rel=1e-9)
    assert GAIN == pytest.approx(-0.00551, rel=1e-3)  # the command scale factor, Table 2.2


def test_block_equals_the_closed_form_averages():
    u = np.random.default_rng(2).uniform(-0.5, 0.5, 200)
    np.testing.assert_allclose(_run(u), averaged_lag(u), rtol=1e-9, atol=1e-15)
    # skipping the first sample is the same model started one sample later
    np.testing.assert_allclose(_run(u, start_s=6.0)[1:], averaged_lag(u[1:]), rtol=1e-9,
                               atol=1e-15)


def test_dc_gain_is_the_closed_form():
    """τ_z/u_r = −G_d·k_t·ω_d·J/(J·ω_d + τ_v) at DC, from the block defaults."""
    m = {q.name: q.default for q in MotorTorqueControl.params}
    f = {q.name: q.default for q in BearingFriction.params}
    j = {q.name: q.default for q in Rotor.params}["wheel_inertia"]
    tv = viscous_coefficient(f["temperature_c"], f["viscous_factor"])
    gain = -m["gd"] * m["kt"] * m["omega_d"] * j / (j * m["omega_d"] + tv)
    steady = _run(np.full(50, 0.2), **averaged_model(0.5), period_s=0.5)[-1]
    np.testing.assert_allclose(steady / 0.2, gain, rtol=1e-9)


def test_written_out_default_is_the_computed_model():
    """DEFAULT_6S (the block's defaults, kept literal so that import skips python-control)
    is averaged_model(6.0) of the wheel blocks' defaults."""
    want = averaged_model(6.0)
    for key in ("a", "b", "c"):
        np.testing.assert_allclose(DEFAULT_6S[key], want[key], rtol=1e-12, atol=1e-300)
    assert DEFAULT_6S["d"] == pytest.approx(want["d"], rel=1e-12)
