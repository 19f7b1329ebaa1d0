"""LinearWheelObserver: the linear wheel model in a diagram equals the offline filter of
fdi/rivals.py and has the closed-form DC gain."""

import numpy as np

from acsflow.blocks.wheel import BearingFriction, MotorTorqueControl, Rotor, viscous_coefficient
from acsflow.fdi.linear import LinearWheelObserver, averaged_model
from acsflow.fdi.rivals import LinearObserver
from acsflow.runtime.harness import BlockHarness


def _run(u, start_s=0.0, **pars):
    h = BlockHarness(LinearWheelObserver, start_s=start_s, **pars)
    x, out = h.initial_state(), []
    for k, v in enumerate(u):
        out.append(float(np.ravel(h.outputs(6.0 * k, x, command=v, torque=0.0)["estimate"])[0]))
        x = h.update(6.0 * k, x, command=v, torque=0.0)
    return np.array(out)


def test_block_equals_the_offline_linear_observer():
    u = np.random.default_rng(2).uniform(-0.5, 0.5, 200)
    want = LinearObserver().estimate(u[None], 6.0)[0]
    np.testing.assert_allclose(_run(u), want, rtol=1e-9, atol=1e-15)
    # skipping the first sample is the same model started one sample later
    np.testing.assert_allclose(_run(u, start_s=6.0)[1:], LinearObserver().estimate(
        u[None, 1:], 6.0)[0], rtol=1e-9, atol=1e-15)


def test_dc_gain_is_the_closed_form():
    """τ_z/u_r = −G_d·k_t·ω_d·J/(J·ω_d + τ_v) at DC (the docstring of LinearObserver)."""
    m = {q.name: q.default for q in MotorTorqueControl.params}
    f = {q.name: q.default for q in BearingFriction.params}
    j = {q.name: q.default for q in Rotor.params}["wheel_inertia"]
    tv = viscous_coefficient(f["temperature_c"], f["viscous_factor"])
    gain = -m["gd"] * m["kt"] * m["omega_d"] * j / (j * m["omega_d"] + tv)
    steady = _run(np.full(50, 0.2), **averaged_model(0.5), period_s=0.5)[-1]
    np.testing.assert_allclose(steady / 0.2, gain, rtol=1e-9)
