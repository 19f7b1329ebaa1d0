"""Tests of the reaction-wheel blocks against closed forms and reaction_wheel.md's numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from kernel_checks import check_batched, check_numba_scalar

from acsflow.blocks import wheel
from acsflow.blocks._core import DOC_SECTIONS
from acsflow.blocks.wheel import (
    BearingFriction,
    EMFTorqueLimiting,
    FrictionTrim,
    MotorDisturbances,
    MotorTorqueControl,
    Rotor,
    SpeedLimiter,
)
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError

GD, OMEGA_D, KT = 0.19, 2000.0, 0.029
TAU_V_23C = 3.84e-4  # eq 2.21 at 23 degC, with the thesis's 1e-2 factor
TAU_C = 0.002
J = 0.0077


# ----------------------------------------------------------------- contract / docstrings
@pytest.mark.parametrize("blk", wheel.BLOCKS, ids=lambda b: b.__name__)
def test_docstring_sections(blk):
    doc = blk.__doc__
    for section in DOC_SECTIONS:
        assert f"\n    {section}\n    {'-' * len(section)}\n" in doc, section
    assert f"type: {blk.__name__}" in doc
    assert "[R]" in doc or blk is Rotor


FEEDTHROUGH_POINTS = {
    MotorTorqueControl: dict(x=[0.2], command=1.0, v_speed=0.1, v_emf=-0.2, i_max=1.0),
    SpeedLimiter: dict(speed=700.0),
    # V_bus = 3 V: negative headroom, so v_emf reads every input
    EMFTorqueLimiting: dict(speed=25.0, current=0.4, v_bus=3.0),
    MotorDisturbances: dict(tau_m=0.01, theta=0.1, omega=25.0),
    BearingFriction: dict(t=3.0, speed=25.0),
    Rotor: dict(x=[25.0, 0.0], motor_torque=0.01, ripple=1e-3, friction=0.0116, noise=1e-5),
    FrictionTrim: dict(t=3.0),
}


@pytest.mark.parametrize("blk", wheel.BLOCKS, ids=lambda b: b.__name__)
def test_declared_feedthrough_matches_measured(blk):
    h = BlockHarness(blk)
    assert h.feedthrough(**FEEDTHROUGH_POINTS[blk]) == h.declared_feedthrough()


@pytest.mark.parametrize(
    "blk, bad",
    [
        (MotorTorqueControl, {"period_s": 0.0}),
        (MotorTorqueControl, {"period_s": -0.01}),
        (MotorTorqueControl, {"omega_d": 0.0}),
        (MotorTorqueControl, {"gd": -0.19}),
        (MotorTorqueControl, {"perid_s": 0.01}),
        (SpeedLimiter, {"omega_s": -1.0}),
        (EMFTorqueLimiting, {"r_in": -2.0}),
        (EMFTorqueLimiting, {"k_f": float("nan")}),
        (MotorDisturbances, {"period_s": 0.0}),
        (MotorDisturbances, {"poles": 36.5}),
        (MotorDisturbances, {"poles": 0}),
        (MotorDisturbances, {"ripple_scale": -1.0}),
        (BearingFriction, {"wheel_inertia": 0.0}),
        (BearingFriction, {"tau_c": -0.002}),
        (Rotor, {"wheel_inertia": 0.0}),
        (Rotor, {"wheel_inertia": -0.0077}),
    ],
)
def test_bad_params_rejected(blk, bad):
    with pytest.raises(ParamError):
        BlockHarness(blk, **bad)


def test_table_2_2_defaults():
    m = BlockHarness(MotorTorqueControl).values[0]
    assert (m["gd"], m["omega_d"], m["kt"], m["v_limit"], m["period_s"], m["i0"]) == (
        0.19, 2000.0, 0.029, 5.0, 0.01, 0.0)
    s = BlockHarness(SpeedLimiter).values[0]
    assert (s["ks"], s["omega_s"]) == (95.0, 690.0)
    e = BlockHarness(EMFTorqueLimiting).values[0]
    assert (e["r_b"], e["r_in"], e["p_q"], e["ke"], e["k_f"], e["v_diode"], e["bus_coeff"]) == (
        2.0, 2.0, 3.0, 0.029, 0.5, 1.0, 0.04)
    d = BlockHarness(MotorDisturbances).values[0]
    assert (d["ripple_b"], d["poles"], d["cogging_c"], d["ripple_scale"]) == (0.22, 36, 0.0, 1.0)
    f = BlockHarness(BearingFriction).values[0]
    assert (f["temperature_c"], f["tau_c"], f["wheel_inertia"], f["theta_a"], f["omega_a"]) == (
        23.0, 0.002, 0.0077, 0.05, 0.2)
    r = BlockHarness(Rotor).values[0]
    assert (r["wheel_inertia"], r["omega0"], r["theta0"]) == (0.0077, 25.0, 0.0)
    assert MotorTorqueControl.rate.kind == "discrete" and MotorDisturbances.rate.kind == "discrete"
    assert Rotor.rate.kind == "continuous"


# ----------------------------------------------------------------- MotorTorqueControl
def _motor_inputs(command, v_speed=0.0, v_emf=0.0, i_max=10.0):
    return dict(command=command, v_speed=v_speed, v_emf=v_emf, i_max=i_max)


@pytest.mark.parametrize("period_s", [1e-4, 5e-4, 0.01])
@pytest.mark.parametrize("i0, v", [(0.0, 2.0), (0.3, -1.5), (-0.2, 4.9)])
def test_motor_zoh_equals_continuous_lag(period_s, i0, v):
    h = BlockHarness(MotorTorqueControl, period_s=period_s)
    target = GD * v
    # closed-form solution of dI/dt = omega_d (G_d V - I) after one period
    exact = target + (i0 - target) * math.exp(-OMEGA_D * period_s)
    assert h.update(x=[i0], **_motor_inputs(v))[0] == pytest.approx(exact, rel=1e-12, abs=1e-15)
    # ... and a fine RK4 integration of the same ODE
    n = 2000
    dt = period_s / n
    i = i0
    for _ in range(n):
        k1 = OMEGA_D * (target - i)
        k2 = OMEGA_D * (target - (i + 0.5 * dt * k1))
        k3 = OMEGA_D * (target - (i + 0.5 * dt * k2))
        k4 = OMEGA_D * (target - (i + dt * k3))
        i += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert h.update(x=[i0], **_motor_inputs(v))[0] == pytest.approx(i, rel=1e-9, abs=1e-12)


def test_motor_many_steps_follow_the_lag_and_outputs_read_state():
    period = 2e-4
    h = BlockHarness(MotorTorqueControl, period_s=period)
    sim = h.simulate(20 * period, dt=period, **_motor_inputs(2.0))
    k = np.arange(21)
    expected = GD * 2.0 * (1 - np.exp(-OMEGA_D * period * k))
    np.testing.assert_allclose(sim["current"], expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(sim["torque"], KT * expected, rtol=1e-12, atol=1e-15)
    out = h.outputs(x=[0.4], **_motor_inputs(-5.0))
    assert out["current"] == 0.4 and out["torque"] == pytest.approx(KT * 0.4)


def test_motor_steady_current_and_full_scale():
    h = BlockHarness(MotorTorqueControl)  # a = exp(-20): steady after one 10 ms step
    assert h.update(x=[0.0], **_motor_inputs(0.4 / GD))[0] == pytest.approx(0.4, rel=1e-8)
    # command clipped at +-5 V: full scale 0.95 A, nominal 1 A limit does not bind
    full = h.update(x=[0.0], **_motor_inputs(12.0, i_max=1.0))[0]
    assert full == pytest.approx(0.95, rel=1e-8)
    assert h.update(x=[0.0], **_motor_inputs(-12.0, i_max=1.0))[0] == pytest.approx(-0.95, 1e-8)
    # torque command scale factor of Table 2.2: G_d k_t = 0.0055 N*m/V
    assert GD * KT == pytest.approx(0.0055, rel=0.01)


def test_motor_feedback_voltages_and_current_limit():
    h = BlockHarness(MotorTorqueControl)
    # the input voltage is the clipped command minus v_speed plus v_emf
    got = h.update(x=[0.0], **_motor_inputs(7.0, v_speed=1.0, v_emf=-0.5))[0]
    assert got == pytest.approx(GD * (5.0 - 1.0 - 0.5), rel=1e-8)
    # current fault: limit binds in both directions
    assert h.update(x=[0.0], **_motor_inputs(5.0, i_max=0.3))[0] == 0.3
    assert h.update(x=[0.0], **_motor_inputs(-5.0, i_max=0.3))[0] == -0.3
    assert h.update(x=[0.0], **_motor_inputs(5.0, i_max=0.0))[0] == 0.0


# ----------------------------------------------------------------- SpeedLimiter
def test_speed_limiter_dead_zone():
    h = BlockHarness(SpeedLimiter)
    for w in (0.0, 25.0, -30.0, 689.999, -689.999, 690.0, -690.0):
        assert h.outputs(speed=w)["v_speed"] == 0.0
    assert h.outputs(speed=700.0)["v_speed"] == pytest.approx(95.0 * 10.0)
    assert h.outputs(speed=-700.0)["v_speed"] == pytest.approx(-95.0 * 10.0)


# ----------------------------------------------------------------- EMFTorqueLimiting
def _i_bus(w, i, vb):
    return (i * i * 2.0 + 0.04 * abs(i) * vb + 3.0 + w * i * 0.029) / (vb - 1.0)


@pytest.mark.parametrize(
    "v_bus, headroom",
    [(8.0, 5.2), (5.0, 1.4), (4.0, -0.17), (3.0, -2.4), (2.0, -7.0), (0.5, -0.23), (0.0, -0.73)],
)
def test_emf_headroom_table_1_4(v_bus, headroom):
    """reaction_wheel.md 1.4: I_m = 0.400 A, omega = 25 rad/s."""
    out = BlockHarness(EMFTorqueLimiting).outputs(speed=25.0, current=0.4, v_bus=v_bus)
    assert out["headroom"] == pytest.approx(headroom, abs=0.05)
    assert out["bus_current"] == pytest.approx(_i_bus(25.0, 0.4, v_bus), rel=1e-12)
    expected_emf = 0.5 * out["headroom"] if out["headroom"] <= 0 else 0.0
    assert out["v_emf"] == pytest.approx(expected_emf, rel=1e-12)
    assert out["valid"] == 1.0


@pytest.mark.parametrize("v_bus, cut_ma", [(8.0, 0), (5.0, 0), (4.0, -17), (3.0, -226),
                                           (2.0, -666), (0.5, -21), (0.0, -69)])
def test_emf_current_cut_ordering(v_bus, cut_ma):
    """Fed-back current cut G_d*K_f*V_h of reaction_wheel.md 1.4."""
    out = BlockHarness(EMFTorqueLimiting).outputs(speed=25.0, current=0.4, v_bus=v_bus)
    assert GD * out["v_emf"] * 1000 == pytest.approx(cut_ma, abs=1.0)


def test_emf_4v_marginal_with_speed():
    h = BlockHarness(EMFTorqueLimiting)
    at_20 = h.outputs(speed=20.0, current=0.334, v_bus=4.0)["headroom"]
    at_30 = h.outputs(speed=30.0, current=0.466, v_bus=4.0)["headroom"]
    assert at_20 == pytest.approx(0.11, abs=0.01)
    assert at_30 == pytest.approx(-0.48, abs=0.01)


def test_emf_regeneration_switches_drops_off():
    h = BlockHarness(EMFTorqueLimiting)
    # below the diode drop I_BUS < 0 so H_b = 0: V_h = V_bus - k_e |omega|
    out = h.outputs(speed=-25.0, current=-0.4, v_bus=0.5)
    assert out["bus_current"] < 0
    assert out["headroom"] == pytest.approx(0.5 - 0.029 * 25.0)
    # braking current (omega I < 0) large enough to make the bus current negative at 8 V
    out = h.outputs(speed=600.0, current=-0.9, v_bus=8.0)
    assert out["bus_current"] < 0
    assert out["headroom"] == pytest.approx(8.0 - 0.029 * 600.0)


def test_emf_sign_symmetry():
    h = BlockHarness(EMFTorqueLimiting)
    for vb in (2.0, 3.0, 0.0):
        a = h.outputs(speed=25.0, current=0.4, v_bus=vb)
        b = h.outputs(speed=-25.0, current=-0.4, v_bus=vb)
        assert b["v_emf"] == pytest.approx(-a["v_emf"]) and a["v_emf"] < 0
        assert b["headroom"] == pytest.approx(a["headroom"])
        assert b["bus_current"] == pytest.approx(a["bus_current"])


def test_emf_singularity_is_finite_and_flagged():
    h = BlockHarness(EMFTorqueLimiting)
    for vb in (1.0, 1.0 + 1e-12, 1.0 - 1e-12, 0.9999):
        out = h.outputs(speed=25.0, current=0.4, v_bus=vb)
        assert all(np.isfinite(v) for v in out.values()), (vb, out)
    at = h.outputs(speed=25.0, current=0.4, v_bus=1.0)
    # denominator bounded at +1e-3 V: I_BUS = power / 1e-3
    assert at["bus_current"] == pytest.approx((0.32 + 0.016 + 3.0 + 0.29) / 1e-3)
    below = h.outputs(speed=25.0, current=0.4, v_bus=0.9999)
    assert below["bus_current"] == pytest.approx(-(0.32 + 0.04 * 0.4 * 0.9999 + 3.29) / 1e-3)
    for vb, valid in [(0.0, 1.0), (0.5, 1.0), (0.9999, 1.0), (1.0, 0.0), (1.3, 0.0),
                      (1.5999, 0.0), (1.6, 1.0), (2.0, 1.0), (8.0, 1.0)]:
        assert h.outputs(speed=25.0, current=0.4, v_bus=vb)["valid"] == valid, vb


# ----------------------------------------------------------------- MotorDisturbances
def _quad_mean_sin(n, theta, omega, period, m=200_000):
    s = np.linspace(0.0, period, m + 1)
    y = np.sin(n * (theta + omega * s))
    # composite Simpson
    return (y[0] + y[-1] + 4 * y[1:-1:2].sum() + 2 * y[2:-1:2].sum()) * (period / m) / 3 / period


@pytest.mark.parametrize(
    "theta, omega",
    [(0.0, 25.0), (0.3, 25.0), (1.7, -30.0), (2.0, 17.4533), (0.1, 3.0), (0.4, 1e-7),
     (0.4, 0.0), (5.0, 690.0)],
)
def test_ripple_equals_numerical_average(theta, omega):
    h = BlockHarness(MotorDisturbances)
    tau_m = 0.0116
    got = h.outputs(tau_m=tau_m, theta=theta, omega=omega)["ripple"]
    expected = 0.22 * tau_m * _quad_mean_sin(36, theta, omega, 0.01)
    assert got == pytest.approx(expected, rel=1e-9, abs=1e-15)


def test_ripple_limits_and_scales():
    h = BlockHarness(MotorDisturbances)
    # omega -> 0: the point value B tau_m sin(N theta)
    assert h.outputs(tau_m=0.01, theta=0.05, omega=0.0)["ripple"] == pytest.approx(
        0.22 * 0.01 * math.sin(36 * 0.05), rel=1e-12)
    # N omega T = 2 pi: one full ripple period per step averages to zero (no aliasing)
    w_alias = 2 * math.pi / (36 * 0.01)
    for theta in (0.0, 0.2, 1.0):
        assert abs(h.outputs(tau_m=0.01, theta=theta, omega=w_alias)["ripple"]) < 1e-16
    base = h.outputs(tau_m=0.01, theta=0.2, omega=25.0)["ripple"]
    h2 = BlockHarness(MotorDisturbances, ripple_scale=3.0)
    assert h2.outputs(tau_m=0.01, theta=0.2, omega=25.0)["ripple"] == pytest.approx(3 * base)
    # cogging adds C <sin N theta> (not scaled by ripple_scale)
    h3 = BlockHarness(MotorDisturbances, ripple_b=0.0, cogging_c=1e-3, ripple_scale=5.0)
    assert h3.outputs(tau_m=0.01, theta=0.2, omega=25.0)["ripple"] == pytest.approx(
        1e-3 * _quad_mean_sin(36, 0.2, 25.0, 0.01), rel=1e-9)


def test_ripple_is_stateless_discrete():
    h = BlockHarness(MotorDisturbances, period_s=0.005)
    assert MotorDisturbances.period_s(h.values[0]) == 0.005
    nxt = h.update(tau_m=0.01, theta=0.2, omega=25.0)
    assert nxt.shape == (0,)


# ----------------------------------------------------------------- BearingFriction
def test_friction_eq_2_21_at_23c():
    h = BlockHarness(BearingFriction)
    # viscous part: difference of two speeds removes the Coulomb term
    f1 = h.outputs(speed=1.0)["friction"]
    f2 = h.outputs(speed=2.0)["friction"]
    assert f2 - f1 == pytest.approx(TAU_V_23C, rel=1e-12)
    assert f1 == pytest.approx(TAU_V_23C + TAU_C, rel=1e-12)
    assert h.outputs(speed=-25.0)["friction"] == pytest.approx(-(TAU_V_23C * 25 + TAU_C))
    assert h.outputs(speed=0.0)["friction"] == 0.0
    cold = BlockHarness(BearingFriction, temperature_c=-30.0).outputs(speed=1.0)["friction"]
    assert cold - TAU_C == pytest.approx(4.9e-4, rel=1e-12)
    alt = BlockHarness(BearingFriction, viscous_factor=1e-4).outputs(speed=1.0)["friction"]
    assert alt - TAU_C == pytest.approx(3.84e-6, rel=1e-12)


@pytest.mark.parametrize("omega, amps", [(20.0, 0.334), (25.0, 0.400), (30.0, 0.466)])
def test_steady_current_balances_friction(omega, amps):
    """reaction_wheel.md 1.4: I_m = (tau_v omega + tau_c)/k_t."""
    friction = BlockHarness(BearingFriction).outputs(speed=omega)["friction"]
    assert friction / KT == pytest.approx(amps, abs=5e-4)


def test_current_fault_knife_edge_speed():
    """reaction_wheel.md 1.7: a 0.4 A limit binds above (0.4 k_t - tau_c)/tau_v = 25.0 rad/s."""
    assert (0.4 * KT - TAU_C) / TAU_V_23C == pytest.approx(25.0, abs=1e-9)
    h = BlockHarness(BearingFriction)
    assert h.outputs(speed=24.9)["friction"] < 0.4 * KT < h.outputs(speed=25.1)["friction"]


def test_torque_noise_eq_2_22():
    h = BlockHarness(BearingFriction)
    amp = J * 0.05 * 0.2**2
    assert amp == pytest.approx(1.54e-5, rel=1e-12)
    for t in (0.0, 1.0, 7.853981633974483, 20.0):
        assert h.outputs(t=t, speed=25.0)["noise"] == pytest.approx(amp * math.sin(0.2 * t),
                                                                    abs=1e-20)
    h2 = BlockHarness(BearingFriction, noise_scale=2.5)
    assert h2.outputs(t=3.0, speed=0.0)["noise"] == pytest.approx(2.5 * amp * math.sin(0.6))


# ----------------------------------------------------------------- Rotor
def test_rotor_derivative_and_reaction_torque():
    h = BlockHarness(Rotor)
    u = dict(motor_torque=0.0116, ripple=1e-4, friction=0.0116, noise=1e-5)
    dx = h.derivative(x=[25.0, 1.0], **u)
    net = 1e-4 + 1e-5
    assert dx[0] == pytest.approx(net / J) and dx[1] == 25.0
    out = h.outputs(x=[25.0, 1.0], **u)
    assert out["reaction_torque"] == pytest.approx(-J * dx[0], rel=1e-12)
    assert out["momentum"] == pytest.approx(J * 25.0)
    assert (out["speed"], out["angle"]) == (25.0, 1.0)
    np.testing.assert_array_equal(h.initial_state(), [25.0, 0.0])


def test_rotor_constant_torque_closed_form():
    h = BlockHarness(Rotor, omega0=20.0)
    tau = 1e-3
    sim = h.simulate(10.0, dt=0.01, motor_torque=tau, ripple=0.0, friction=0.0, noise=0.0)
    t = sim["time"]
    np.testing.assert_allclose(sim["speed"], 20.0 + tau * t / J, rtol=1e-12)
    np.testing.assert_allclose(sim["angle"], 20.0 * t + tau * t**2 / (2 * J), rtol=1e-10,
                               atol=1e-10)


def test_wheel_spins_up_to_friction_equilibrium():
    """Motor + friction + rotor kernels wired by hand: a 0.400 A command holds 25 rad/s."""
    motor = BlockHarness(MotorTorqueControl)
    fric = BlockHarness(BearingFriction)
    rotor = BlockHarness(Rotor, omega0=20.0)
    dt = 0.01
    i_m = np.array([0.0])
    x = rotor.initial_state()
    for k in range(15000):  # 150 s, time constant J/tau_v = 20 s
        t = k * dt
        torque = motor.outputs(t, x=i_m, **_motor_inputs(0.4 / GD, i_max=1.0))["torque"]
        f = fric.outputs(t, speed=x[0])
        u = dict(motor_torque=torque, ripple=0.0, friction=f["friction"], noise=0.0)
        i_m = motor.update(t, x=i_m, **_motor_inputs(0.4 / GD, i_max=1.0))
        x = x + dt * rotor.derivative(t, x=x, **u)
    assert x[0] == pytest.approx(25.0 - 5.0 * math.exp(-7.5), abs=0.02)


@pytest.mark.parametrize("blk", wheel.BLOCKS, ids=lambda b: b.__name__)
def test_kernels_compile_with_numba(blk, numba_ops):
    point = {k: v for k, v in FEEDTHROUGH_POINTS[blk].items() if k != "t"}
    check_numba_scalar(blk, **point)


def test_kernels_compile_with_numba_other_branches(numba_ops):
    check_numba_scalar(MotorTorqueControl, x=[0.9], command=-8.0, v_speed=0.0, v_emf=0.0, i_max=0.3)
    check_numba_scalar(SpeedLimiter, speed=-20.0)
    check_numba_scalar(EMFTorqueLimiting, speed=-25.0, current=-0.4, v_bus=0.9999)  # H_b = 0
    check_numba_scalar(EMFTorqueLimiting, speed=25.0, current=0.4, v_bus=1.3)  # invalid band
    check_numba_scalar(MotorDisturbances, tau_m=0.01, theta=0.4, omega=1e-7)  # series branch
    check_numba_scalar(BearingFriction, t=7.0, speed=0.0)


BATCH_CASES = {
    MotorTorqueControl: [
        dict(params={}, x=[0.2], inputs=dict(command=1.0, v_speed=0.1, v_emf=-0.2, i_max=1.0)),
        dict(params={"period_s": 2e-4, "gd": 0.25}, x=[-0.1],
             inputs=dict(command=-7.0, v_speed=0.0, v_emf=0.3, i_max=1.0)),
        dict(params={"omega_d": 500.0, "v_limit": 3.0}, x=[0.5],
             inputs=dict(command=4.0, v_speed=-0.5, v_emf=0.0, i_max=0.3)),  # limit binds
    ],
    SpeedLimiter: [
        dict(params={}, inputs=dict(speed=700.0)),
        dict(params={"ks": 10.0}, inputs=dict(speed=-720.0)),
        dict(params={"omega_s": 100.0}, inputs=dict(speed=50.0)),  # inside the dead zone
    ],
    EMFTorqueLimiting: [
        dict(params={}, inputs=dict(speed=25.0, current=0.4, v_bus=3.0)),
        dict(params={"k_f": 0.8, "r_in": 1.0}, inputs=dict(speed=-30.0, current=-0.5, v_bus=0.5)),
        dict(params={"v_valid_min": 2.0}, inputs=dict(speed=20.0, current=0.3, v_bus=1.0)),
    ],
    MotorDisturbances: [
        dict(params={}, inputs=dict(tau_m=0.0116, theta=0.3, omega=25.0)),
        dict(params={"poles": 12, "ripple_scale": 2.0}, inputs=dict(tau_m=-0.01, theta=1.7,
                                                                     omega=-30.0)),
        dict(params={"cogging_c": 1e-3, "period_s": 0.005},
             inputs=dict(tau_m=0.02, theta=0.4, omega=1e-7)),  # series branch
    ],
    BearingFriction: [
        dict(params={}, inputs=dict(speed=25.0)),
        dict(params={"temperature_c": -30.0, "noise_scale": 2.0}, inputs=dict(speed=-690.0)),
        dict(params={"omega_a": 0.5, "tau_c": 0.0}, inputs=dict(speed=0.0)),
    ],
    Rotor: [
        dict(params={}, x=[25.0, 0.0],
             inputs=dict(motor_torque=0.01, ripple=1e-3, friction=0.0116, noise=1e-5)),
        dict(params={"wheel_inertia": 0.01}, x=[-30.0, 2.0],
             inputs=dict(motor_torque=-0.02, ripple=0.0, friction=-0.0135, noise=0.0)),
        dict(params={"omega0": 5.0}, x=None,
             inputs=dict(motor_torque=0.0, ripple=-1e-4, friction=0.004, noise=2e-5)),
    ],
    FrictionTrim: [dict(params={"omega0": w}, inputs={}) for w in (25.0, -3.0, 0.0)],
}


@pytest.mark.parametrize("blk", wheel.BLOCKS, ids=lambda b: b.__name__)
def test_batched_equals_per_scenario(blk):
    check_batched(blk, BATCH_CASES[blk], t=3.7)


# ----------------------------------------------------------------- FrictionTrim
@pytest.mark.parametrize("omega0, temp", [(25.0, 23.0), (-25.0, 23.0), (20.0, 23.0), (30.0, 60.0),
                                          (0.5, 23.0), (-0.5, -10.0), (0.0, 23.0)])
def test_friction_trim_balances_the_bearing_friction(omega0, temp):
    """k_t·G_d·u_trim equals BearingFriction's torque at (ω0, T): the motor torque of the
    trim holds the wheel at ω0, any sign; 2.105 V at 25 rad/s and 23 degC."""
    trim = BlockHarness(FrictionTrim, omega0=omega0, temperature_c=temp).outputs()["trim"]
    friction = BlockHarness(BearingFriction, temperature_c=temp).outputs(speed=omega0)["friction"]
    assert KT * GD * trim == pytest.approx(friction, rel=1e-14, abs=1e-300)
    tau_v = (0.049 - 0.0002 * (temp + 30.0)) * 1e-2
    assert trim == pytest.approx((tau_v * omega0 + TAU_C * np.sign(omega0)) / (KT * GD), rel=1e-12)
    if (omega0, temp) == (25.0, 23.0):
        assert trim == pytest.approx(2.105, abs=5e-4)


def test_friction_trim_compiles(numba_ops):
    check_numba_scalar(FrictionTrim, {"omega0": -20.0, "temperature_c": 40.0})
