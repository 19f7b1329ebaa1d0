"""Tests of the body-dynamics blocks (eq 2.29 and revised eq 2.27)."""

from __future__ import annotations

import numpy as np
import pytest
from kernel_checks import check_batched, check_numba_scalar

from acsflow.blocks import body
from acsflow.blocks._core import DOC_SECTIONS
from acsflow.blocks.body import Body1Axis, Body3Axis
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.integrators import rk4
from acsflow.runtime.params import ParamError

I3 = np.array([17.0, 15.0, 22.0])


@pytest.mark.parametrize("blk", body.BLOCKS, ids=lambda b: b.__name__)
def test_docstring_sections(blk):
    for section in DOC_SECTIONS:
        assert f"\n    {section}\n    {'-' * len(section)}\n" in blk.__doc__, section
    assert f"type: {blk.__name__}" in blk.__doc__


def test_feedthrough_none():
    h = BlockHarness(Body1Axis)
    assert h.feedthrough(x=[0.1, 0.01], torque=1e-3, disturbance=1e-5) == h.declared_feedthrough()
    assert h.declared_feedthrough() == {"angle": set(), "rate": set()}
    h3 = BlockHarness(Body3Axis)
    got = h3.feedthrough(x=[0.1, 0.2, 0.3, 1e-3, 2e-3, 3e-3], torque=[1e-3, 0, 0],
                         disturbance=[0, 1e-5, 0])
    assert got == h3.declared_feedthrough() == {"angle": set(), "rate": set()}


@pytest.mark.parametrize(
    "blk, bad",
    [
        (Body1Axis, {"inertia": 0.0}),
        (Body1Axis, {"inertia": -22.0}),
        (Body1Axis, {"inertia": [22.0, 17.0]}),
        (Body3Axis, {"inertia": [17.0, 0.0, 22.0]}),
        (Body3Axis, {"inertia": [17.0, 15.0]}),
        (Body3Axis, {"inertia": 22.0}),
        (Body3Axis, {"rate0": [0.0, 0.0]}),
        (Body3Axis, {"angle0": [0.0, float("inf"), 0.0]}),
        (Body3Axis, {"inertial": [17.0, 15.0, 22.0]}),
    ],
)
def test_bad_params_rejected(blk, bad):
    with pytest.raises(ParamError):
        BlockHarness(blk, **bad)


def test_defaults():
    assert BlockHarness(Body1Axis).values[0]["inertia"] == 22.0
    np.testing.assert_array_equal(BlockHarness(Body3Axis).values[0]["inertia"], I3)
    np.testing.assert_array_equal(BlockHarness(Body1Axis, angle0=0.1, rate0=0.2).initial_state(),
                                  [0.1, 0.2])
    h = BlockHarness(Body3Axis, angle0=[1, 2, 3], rate0=[4, 5, 6])
    np.testing.assert_array_equal(h.initial_state(), [1, 2, 3, 4, 5, 6])


def test_body1_constant_torque_parabola():
    tau, dis, inertia = 2e-3, 5e-5, 22.0
    h = BlockHarness(Body1Axis, inertia=inertia)
    sim = h.simulate(50.0, dt=0.01, torque=tau, disturbance=dis)
    t = sim["time"]
    np.testing.assert_allclose(sim["angle"], (tau + dis) * t**2 / (2 * inertia), rtol=1e-10,
                               atol=1e-15)
    np.testing.assert_allclose(sim["rate"], (tau + dis) * t / inertia, rtol=1e-10, atol=1e-15)


def test_body1_initial_rate():
    h = BlockHarness(Body1Axis, angle0=0.1, rate0=-0.01)
    sim = h.simulate(5.0, dt=0.01, torque=0.0, disturbance=0.0)
    np.testing.assert_allclose(sim["angle"], 0.1 - 0.01 * sim["time"], rtol=1e-12)


def test_body3_derivative_is_euler_equation():
    h = BlockHarness(Body3Axis)
    w = np.array([1e-3, -2e-3, 3e-3])
    tau = np.array([1e-4, 2e-4, -3e-4])
    dis = np.array([5e-5, -5e-5, 1e-5])
    dx = h.derivative(x=np.r_[0.1, 0.2, 0.3, w], torque=tau, disturbance=dis)
    np.testing.assert_array_equal(dx[:3], w)
    # I dw/dt = tau + dis - w x (I w)
    expected = (tau + dis - np.cross(w, I3 * w)) / I3
    np.testing.assert_allclose(dx[3:], expected, rtol=1e-14)
    # revised eq 2.27 written out for x
    assert dx[3] == pytest.approx((tau[0] + dis[0] - w[1] * w[2] * (22 - 15)) / 17, rel=1e-14)


def test_body3_decoupled_when_at_rest():
    h = BlockHarness(Body3Axis)
    dx = h.derivative(x=np.zeros(6), torque=[1e-3, 0, 0], disturbance=[0, 0, 0])
    np.testing.assert_allclose(dx, [0, 0, 0, 1e-3 / 17, 0, 0])
    # one axis driven (torque + disturbance): the others stay at rest, the driven one is 1/(I s^2)
    sim = h.simulate(10.0, dt=0.01, torque=[0.0, 0.0, 2e-3], disturbance=[0.0, 0.0, 1e-4])
    t = sim["time"]
    np.testing.assert_allclose(sim["angle"][:, 2], 2.1e-3 * t**2 / 44, rtol=1e-8, atol=1e-15)
    assert np.all(sim["angle"][:, :2] == 0) and np.all(sim["rate"][:, :2] == 0)
    # two axes driven: the gyroscopic term couples in the third (revised eq 2.27)
    sim = h.simulate(10.0, dt=0.01, torque=[0.0, 2e-3, 2e-3], disturbance=[0.0, 0.0, 0.0])
    assert np.all(sim["rate"][1:, 0] < 0)  # dw_x = -w_y w_z (I_zz - I_yy)/I_xx < 0


def _energy_momentum(rates):
    energy = 0.5 * np.sum(I3 * rates**2, axis=-1)
    momentum = np.linalg.norm(I3 * rates, axis=-1)
    return energy, momentum


@pytest.mark.parametrize("duration, scale", [(1000.0, 1e-3), (100.0, 0.1)])
def test_body3_torque_free_conserves_energy_and_momentum(duration, scale):
    """RK4 at dt = 0.01 s on the kernel directly (the harness loop is slow for 1e5 steps)."""
    rate0 = scale * np.array([1.0, 0.5, -0.8])
    h = BlockHarness(Body3Axis, rate0=list(rate0))
    # one scenario, as the compiled backend calls the kernel: x (6,), (3,) inputs and params
    zero = np.zeros(3)
    u = Body3Axis.InputTuple(torque=zero, disturbance=zero)
    p = Body3Axis.ParamTuple(*[h.arrays[q.name][0] for q in Body3Axis.params])

    def f(t, xs):
        return [np.array(Body3Axis.derivative(t, xs[0], u, p))]

    dt = 0.01
    n = int(round(duration / dt))
    x = h.initial_state()
    assert x.shape == (6,)
    rates = np.empty((n + 1, 3))
    rates[0] = x[3:]
    for k in range(n):
        x = rk4.step(f, k * dt, [x], dt)[0]
        rates[k + 1] = x[3:]
    energy, momentum = _energy_momentum(rates)
    assert np.max(np.abs(energy / energy[0] - 1)) < 1e-9
    assert np.max(np.abs(momentum / momentum[0] - 1)) < 1e-9
    # the rates really move (coupling exercised) in the fast case
    if scale == 0.1:
        assert np.ptp(rates[:, 1]) > 0.01
    # the harness agrees with this loop over a short span
    sim = h.simulate(1.0, dt=dt, torque=[0.0, 0.0, 0.0], disturbance=[0.0, 0.0, 0.0])
    np.testing.assert_allclose(sim["rate"], rates[:101], rtol=1e-14)


def test_kernels_compile_with_numba(numba_ops):
    check_numba_scalar(Body1Axis, x=[0.1, 0.01], torque=1e-3, disturbance=1e-5)
    check_numba_scalar(Body3Axis, x=[0.1, 0.2, 0.3, 1e-3, 2e-3, 3e-3], torque=[1e-3, 0.0, 2e-3],
                 disturbance=[0.0, 1e-5, 0.0])
    check_numba_scalar(Body3Axis, {"inertia": [5.0, 30.0, 12.0]}, x=[0.0, 0.0, 0.0, 0.1, -0.2, 0.3],
                 torque=[0.0, 0.0, 0.0], disturbance=[1e-4, 0.0, -1e-4])


def test_batched_equals_per_scenario():
    check_batched(Body1Axis, [
        dict(params={}, x=[0.1, 0.01], inputs=dict(torque=1e-3, disturbance=1e-5)),
        dict(params={"inertia": 15.0}, x=[-0.2, 0.0], inputs=dict(torque=-2e-3, disturbance=0.0)),
        dict(params={"angle0": 0.3, "rate0": -0.02}, x=None,
             inputs=dict(torque=0.0, disturbance=-5e-5)),
    ])
    check_batched(Body3Axis, [
        dict(params={}, x=[0.1, 0.2, 0.3, 1e-3, 2e-3, 3e-3],
             inputs=dict(torque=[1e-3, 0.0, 2e-3], disturbance=[0.0, 1e-5, 0.0])),
        dict(params={"inertia": [5.0, 30.0, 12.0]}, x=[0.0, -0.1, 0.0, 0.1, -0.2, 0.3],
             inputs=dict(torque=[0.0, -1e-3, 0.0], disturbance=[1e-4, 0.0, -1e-4])),
        dict(params={"rate0": [0.01, 0.0, -0.02], "angle0": [1.0, 2.0, 3.0]}, x=None,
             inputs=dict(torque=[2e-3, 2e-3, 2e-3], disturbance=[0.0, 0.0, 0.0])),
    ])
