"""Tests of the body-dynamics blocks (eq 2.29; the three-axis gyrostat and revised eq 2.27)."""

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
ZERO = [0.0, 0.0, 0.0]


def _inputs(torque=ZERO, wheel_momentum=ZERO, disturbance=ZERO, setpoint=ZERO):
    return dict(torque=torque, wheel_momentum=wheel_momentum, disturbance=disturbance,
                setpoint=setpoint)


def _rotate(q, v):
    """v (..., 3) from body to inertial axes: q ⊗ (0, v) ⊗ q* (q scalar first, unit)."""
    q0, qv = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(qv, v)
    return v + q0 * t + np.cross(qv, t)


def _kernel_loop(block_params, duration, dt, u_of_t, x0=None):
    """RK4 on Body3Axis's kernels for one scenario, as the compiled backend calls them
    (the harness loop is slow for 1e5 steps); returns times and states (n+1, 7)."""
    h = BlockHarness(Body3Axis, **block_params)
    p = Body3Axis.ParamTuple(*[h.arrays[q.name][0] for q in Body3Axis.params])

    def f(t, xs):
        u = Body3Axis.InputTuple(**{k: np.asarray(v, float) for k, v in u_of_t(t).items()})
        return [np.array(Body3Axis.derivative(t, xs[0], u, p))]

    n = int(round(duration / dt))
    x = h.initial_state() if x0 is None else np.asarray(x0, float)
    xs = np.empty((n + 1, x.size))
    xs[0] = x
    for k in range(n):
        x = rk4.step(f, k * dt, [x], dt)[0]
        xs[k + 1] = x
    return np.arange(n + 1) * dt, xs, h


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
    got = h3.feedthrough(x=[0.9, 0.1, 0.2, 0.3, 1e-3, 2e-3, 3e-3], **_inputs(
        torque=[1e-3, 0, 0], wheel_momentum=[0.2, 0.1, 0.3], disturbance=[0, 1e-5, 0],
        setpoint=[0.1, -0.2, 0.3]))
    assert got == h3.declared_feedthrough() == {
        "angle": set(), "rate": set(), "error": {"setpoint"}, "momentum": {"wheel_momentum"}}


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
        (Body3Axis, {"gyrostat": 2}),
        (Body3Axis, {"k_norm": -1.0}),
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
    h = BlockHarness(Body3Axis, angle0=[0.1, 0.2, 0.3], rate0=[4, 5, 6], gyrostat=False)
    np.testing.assert_array_equal(h.initial_state(), [1, 0.05, 0.1, 0.15, 4, 5, 6])
    h = BlockHarness(Body3Axis, angle0=[0.1, -0.2, 2.5], rate0=[4, 5, 6])
    x0 = h.initial_state()
    assert np.linalg.norm(x0[:4]) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_array_equal(x0[4:], [4, 5, 6])
    # the Euler angles of the initial quaternion are angle0 (3-2-1 round trip)
    np.testing.assert_allclose(h.outputs(x=x0, **_inputs())["angle"], [0.1, -0.2, 2.5],
                               rtol=1e-14)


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


def test_thesis_mode_is_eq_2_27_with_small_angles():
    """gyrostat: false: the revised eq 2.27 (no wheel momentum), dθ/dt = ω, bit for bit the
    6-state body (θ, ω) the thesis integrates, even with wheel momentum applied."""
    w = np.array([1e-3, -2e-3, 3e-3])
    tau = np.array([1e-4, 2e-4, -3e-4])
    dis = np.array([5e-5, -5e-5, 1e-5])
    h = BlockHarness(Body3Axis, gyrostat=False)
    dx = h.derivative(x=np.r_[1.0, 0.05, 0.1, 0.15, w], **_inputs(tau, [0.2, 0.3, 0.1], dis))
    np.testing.assert_array_equal(dx[:4], np.r_[0.0, 0.5 * w])
    expected = (tau + dis - np.cross(w, I3 * w)) / I3  # I dw/dt = tau + dis - w x (I w)
    np.testing.assert_allclose(dx[4:], expected, rtol=1e-14)
    assert dx[4] == (tau[0] + dis[0] - w[1] * w[2] * (22 - 15)) / 17  # eq 2.27 written out

    def old(t, xs):  # the thesis's body: state (θ, ω)
        om = xs[0][3:]
        d = np.array([0.0, 2e-3, 2e-3]) - np.cross(om, I3 * om)
        return [np.r_[om, d / I3]]

    x = np.r_[0.01, -0.02, 0.03, 1e-3, 0.0, -1e-3]
    ref = [x]
    for k in range(1000):
        x = rk4.step(old, k * 0.01, [x], 0.01)[0]
        ref.append(x)
    ref = np.array(ref)
    sp = np.array([0.05, 0.0, -0.02])
    sim = BlockHarness(Body3Axis, gyrostat=False, angle0=[0.01, -0.02, 0.03],
                       rate0=[1e-3, 0.0, -1e-3]).simulate(
        10.0, dt=0.01, **_inputs([0.0, 2e-3, 2e-3], [0.2, 0.2, 0.2], ZERO, sp))
    np.testing.assert_array_equal(sim["angle"], ref[:, :3])
    np.testing.assert_array_equal(sim["rate"], ref[:, 3:])
    np.testing.assert_array_equal(sim["error"], sp - ref[:, :3])


def test_gyrostat_derivative():
    """I dω/dt = τ_w + τ_ext − ω×(Iω + h_w);  dq/dt = ½ q⊗(0, ω) on the unit sphere."""
    w = np.array([1e-2, -2e-2, 3e-2])
    tau, dis, hw = np.array([1e-4, 2e-4, -3e-4]), np.array([5e-5, -5e-5, 1e-5]), np.array(
        [0.19, -0.1, 0.25])
    q = np.array([0.9, 0.1, -0.3, 0.2])
    q /= np.linalg.norm(q)
    dx = BlockHarness(Body3Axis).derivative(x=np.r_[q, w], **_inputs(tau, hw, dis))
    np.testing.assert_allclose(dx[4:], (tau + dis - np.cross(w, I3 * w + hw)) / I3, rtol=1e-13)
    q0, qv = q[0], q[1:]  # q ⊗ (0, ω) = (−qv·ω, q0 ω + qv × ω)
    np.testing.assert_allclose(dx[:4], 0.5 * np.r_[-qv @ w, q0 * w + np.cross(qv, w)],
                               rtol=1e-13, atol=1e-18)


def test_momentum_output_and_rest():
    h = BlockHarness(Body3Axis)
    out = h.outputs(x=[1, 0, 0, 0, 1e-3, 2e-3, -1e-3], **_inputs(wheel_momentum=[0.2, 0.1, 0.0]))
    np.testing.assert_allclose(out["momentum"], [0.2 + 0.017, 0.1 + 0.03, -0.022], rtol=1e-14)
    # one axis driven, its own wheel spinning: the others stay at rest, 1/(I s^2)
    sim = h.simulate(10.0, dt=0.01, **_inputs([0.0, 0.0, 2e-3], [0.0, 0.0, 0.19],
                                               [0.0, 0.0, 1e-4]))
    t = sim["time"]
    np.testing.assert_allclose(sim["angle"][:, 2], 2.1e-3 * t**2 / 44, rtol=1e-9, atol=1e-15)
    assert np.all(sim["rate"][:, :2] == 0)
    # a spinning roll wheel couples the yaw slew into pitch: I_y dω_y/dt = −ω_z h_x
    sim = h.simulate(10.0, dt=0.01, **_inputs([0.0, 0.0, 2e-3], [0.19, 0.0, 0.0], ZERO))
    wz = 2e-3 * t / 22
    np.testing.assert_allclose(sim["rate"][:, 1], -0.19 * 2e-3 * t**2 / (2 * 22 * 15),
                               rtol=2e-3, atol=1e-15)
    assert np.max(np.abs(sim["rate"][:, 2] - wz)) < 5e-3 * wz[-1]  # second order


def test_torque_free_gyrostat_conserves_inertial_momentum_and_energy():
    """Spinning wheels (h_w constant, no torque): the inertial momentum vector R(q)(Iω + h_w)
    and the energy ½ωᵀIω are constant; 1000 s, < 1e-9 relative."""
    hw = np.array([0.19, -0.12, 0.25])
    t, xs, h = _kernel_loop({"rate0": [0.02, -0.01, 0.015], "angle0": [0.3, -0.2, 1.0]},
                            1000.0, 0.02, lambda t: _inputs(wheel_momentum=hw))
    q, w = xs[:, :4], xs[:, 4:]
    assert np.max(np.abs(np.linalg.norm(q, axis=1) - 1.0)) < 1e-10  # held there by k_norm
    hn = _rotate(q / np.linalg.norm(q, axis=1)[:, None], I3 * w + hw)
    energy = 0.5 * np.sum(I3 * w**2, axis=1)
    dh = np.linalg.norm(hn - hn[0], axis=1) / np.linalg.norm(hn[0])
    de = np.abs(energy / energy[0] - 1.0)
    print(f"gyrostat 1000 s: |dH_N|/|H_N| max {dh.max():.2e}, energy {de.max():.2e}")
    assert dh.max() < 1e-9 and de.max() < 1e-9
    assert np.ptp(w[:, 0]) > 0.01 and np.ptp(q[:, 3]) > 0.5  # it really tumbles


def test_axisymmetric_nutation_frequency():
    """I_x = I_y = I_t: ω_t turns at λ = ((I_a − I_t)ω_z + h_z)/I_t (ω_x = A cos λt,
    ω_y = A sin λt), ω_z constant."""
    it, ia, wz, hz, a = 15.0, 22.0, 0.05, 0.2, 1e-3
    lam = ((ia - it) * wz + hz) / it
    t, xs, _ = _kernel_loop({"inertia": [it, it, ia], "rate0": [a, 0.0, wz]}, 600.0, 0.05,
                            lambda t: _inputs(wheel_momentum=[0.0, 0.0, hz]))
    np.testing.assert_allclose(xs[:, 4], a * np.cos(lam * t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(xs[:, 5], a * np.sin(lam * t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(xs[:, 6], wz, rtol=1e-12)
    # without the wheel the frequency is (I_a − I_t) ω_z / I_t: the wheel term matters
    assert abs(lam - (ia - it) * wz / it) > 0.3 * lam


def test_against_solve_ivp():
    """Driven gyrostat (wheel momenta h(t), their reaction −dh/dt, an external torque),
    against scipy's DOP853 at rtol 1e-12 on an independent formulation."""
    from scipy.integrate import solve_ivp

    h0, ha, b = np.array([0.19, 0.15, -0.2]), np.array([0.02, -0.03, 0.01]), 0.05
    ext = np.array([1e-4, -5e-5, 2e-5])

    def hw(t):
        return h0 + ha * np.sin(b * t)

    def u_of_t(t):
        return _inputs(-ha * b * np.cos(b * t), hw(t), ext + 1e-4 * np.sin(0.01 * t))

    def rhs(t, y):
        q, w = y[:4], y[4:]
        om = np.array([[0, -w[0], -w[1], -w[2]], [w[0], 0, w[2], -w[1]],
                       [w[1], -w[2], 0, w[0]], [w[2], w[1], -w[0], 0]])
        u = u_of_t(t)
        tq = np.asarray(u["torque"]) + np.asarray(u["disturbance"])
        return np.r_[0.5 * om @ q, (tq - np.cross(w, I3 * w + hw(t))) / I3]

    params = {"rate0": [0.01, -0.02, 0.015], "angle0": [0.1, 0.2, -0.3]}
    t, xs, h = _kernel_loop(params, 300.0, 0.01, u_of_t)
    ref = solve_ivp(rhs, (0.0, 300.0), h.initial_state(), method="DOP853", rtol=1e-12,
                    atol=1e-14, t_eval=t[::1000])
    np.testing.assert_allclose(xs[::1000, 4:], ref.y[4:].T, rtol=0, atol=1e-11)
    np.testing.assert_allclose(xs[::1000, :4], ref.y[:4].T, rtol=0, atol=1e-10)


def test_error_is_the_shortest_rotation():
    h = BlockHarness(Body3Axis)
    x = h.initial_state().copy()
    x[:4] = BlockHarness(Body3Axis, angle0=[0.0, 0.0, np.radians(170.0)]).initial_state()[:4]
    out = h.outputs(x=x, **_inputs(setpoint=[0.0, 0.0, np.radians(-170.0)]))
    np.testing.assert_allclose(np.degrees(out["error"]), [0.0, 0.0, 20.0], atol=1e-10)
    np.testing.assert_allclose(np.degrees(out["angle"][2]), 170.0, rtol=1e-13)
    # small angles: error = setpoint − angle to second order (the thesis's error)
    gaps = []
    for scale in (1.0, 0.5, 0.25):
        a, sp = scale * np.radians([2.0, -3.0, 4.0]), scale * np.radians([3.0, -5.0, 5.0])
        x[:4] = BlockHarness(Body3Axis, angle0=list(a)).initial_state()[:4]
        e = h.outputs(x=x, **_inputs(setpoint=list(sp)))["error"]
        gaps.append(np.max(np.abs(e - (sp - a))))
    assert gaps[0] < 0.1 * np.max(np.abs(sp - a)) / 0.25  # 0.08 deg at 3-5 deg setpoints
    np.testing.assert_allclose(np.array(gaps[:2]) / gaps[1:], 4.0, rtol=0.02)
    # at the commanded attitude the error is zero (the sign flip q ~ −q changes nothing)
    x[:4] = -BlockHarness(Body3Axis, angle0=list(sp)).initial_state()[:4]
    np.testing.assert_allclose(h.outputs(x=x, **_inputs(setpoint=list(sp)))["error"], 0.0,
                               atol=1e-15)


def test_quaternion_norm_is_restored():
    """|q| off the unit sphere relaxes at 2·k_norm; the outputs read q/|q|."""
    x0 = np.r_[1.02 * np.array([1.0, 0.0, 0.0, 0.0]), 0.0, 0.0, 0.01]
    t, xs, h = _kernel_loop({}, 5.0, 0.01, lambda t: _inputs(), x0=x0)
    n2 = np.sum(xs[:, :4] ** 2, axis=1)  # d|q|²/dt = 2k(1 − |q|²)|q|²: logistic
    c = (1.0 - 1.02**2) / 1.02**2
    np.testing.assert_allclose(n2, 1.0 / (1.0 + c * np.exp(-2.0 * t)), rtol=1e-8)
    yaw = h.outputs(x=xs[-1], **_inputs())["angle"][2]
    assert yaw == pytest.approx(0.05, rel=1e-8)


def test_kernels_compile_with_numba(numba_ops):
    check_numba_scalar(Body1Axis, x=[0.1, 0.01], torque=1e-3, disturbance=1e-5)
    x = [0.9, 0.1, 0.2, 0.3, 1e-3, 2e-3, 3e-3]
    check_numba_scalar(Body3Axis, x=x, **_inputs([1e-3, 0.0, 2e-3], [0.2, 0.1, 0.3],
                                                 [0.0, 1e-5, 0.0], [0.1, 0.2, -0.1]))
    check_numba_scalar(Body3Axis, {"inertia": [5.0, 30.0, 12.0], "gyrostat": False}, x=x,
                       **_inputs([0.0, 0.0, 0.0], [0.2, 0.2, 0.2], [1e-4, 0.0, -1e-4]))
    check_numba_scalar(Body3Axis, x=[1.0, 0, 0, 0, 0, 0, 0], **_inputs())  # zero error branch


def test_batched_equals_per_scenario():
    check_batched(Body1Axis, [
        dict(params={}, x=[0.1, 0.01], inputs=dict(torque=1e-3, disturbance=1e-5)),
        dict(params={"inertia": 15.0}, x=[-0.2, 0.0], inputs=dict(torque=-2e-3, disturbance=0.0)),
        dict(params={"angle0": 0.3, "rate0": -0.02}, x=None,
             inputs=dict(torque=0.0, disturbance=-5e-5)),
    ])
    check_batched(Body3Axis, [
        dict(params={}, x=[0.9, 0.1, 0.2, 0.3, 1e-3, 2e-3, 3e-3],
             inputs=_inputs([1e-3, 0.0, 2e-3], [0.2, 0.1, 0.3], [0.0, 1e-5, 0.0], [0.1, 0, 0])),
        dict(params={"inertia": [5.0, 30.0, 12.0], "gyrostat": False},
             x=[1.0, -0.1, 0.0, 0.05, 0.1, -0.2, 0.3],
             inputs=_inputs([0.0, -1e-3, 0.0], [0.2, 0.2, 0.2], [1e-4, 0.0, -1e-4])),
        dict(params={"rate0": [0.01, 0.0, -0.02], "angle0": [1.0, 2.0, 3.0]}, x=None,
             inputs=_inputs([2e-3, 2e-3, 2e-3], ZERO, ZERO, [-1.0, 0.5, 3.0])),
    ])
