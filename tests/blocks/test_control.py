"""Tests of the controller and sensor blocks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from kernel_checks import check_batched, check_numba_scalar

from acsflow.blocks import control
from acsflow.blocks._core import DOC_SECTIONS
from acsflow.blocks.control import PID, LaggedSensor, Sensor
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError

KD, Z1, Z2 = -1000.0, 0.15, 0.002


@pytest.mark.parametrize("blk", control.BLOCKS, ids=lambda b: b.__name__)
def test_docstring_sections(blk):
    for section in DOC_SECTIONS:
        assert f"\n    {section}\n    {'-' * len(section)}\n" in blk.__doc__, section
    assert f"type: {blk.__name__}" in blk.__doc__


def test_declared_feedthrough_matches_measured():
    h = BlockHarness(PID)
    assert h.feedthrough(x=[0.01], error=0.01, trim=2.0, rate=1e-3) == \
        h.declared_feedthrough() == {"command": {"error", "rate", "trim"}}
    s = BlockHarness(Sensor)
    assert s.feedthrough(u=0.3) == s.declared_feedthrough() == {"y": {"u"}}
    lag = BlockHarness(LaggedSensor)
    assert lag.feedthrough(x=[0.2], u=0.3) == lag.declared_feedthrough() == {"y": set()}


@pytest.mark.parametrize(
    "blk, bad",
    [
        (PID, {"u_limit": 0.0}),
        (PID, {"kd": float("nan")}),
        (PID, {"k_d": -1000.0}),
        (LaggedSensor, {"tau_s": 0.0}),
        (LaggedSensor, {"tau_s": -0.1}),
        (Sensor, {"ks": "one"}),
    ],
)
def test_bad_params_rejected(blk, bad):
    with pytest.raises(ParamError):
        BlockHarness(blk, **bad)


def test_pid_defaults_from_reaction_wheel_md():
    v = BlockHarness(PID).values[0]
    assert (v["kd"], v["z1"], v["z2"], v["u_limit"]) == (-1000.0 * 22 / 22, 0.15, 0.002, 5.0)


def test_pid_trim_is_the_initial_command():
    """The loop starts at the trim: the integral starts at 0 and the command at zero error
    and rate is the trim; the trim is a plain offset at any error."""
    trim = (3.84e-4 * 25.0 + 0.002) / (0.029 * 0.19)  # friction trim at 25 rad/s, 2.105 V
    h = BlockHarness(PID)
    x0 = h.initial_state()
    assert x0[0] == 0.0
    assert h.outputs(x=x0, error=0.0, trim=trim, rate=0.0)["command"] == trim
    off = h.outputs(x=[0.3], error=0.01, trim=0.0, rate=1e-3)["command"]
    on = h.outputs(x=[0.3], error=0.01, trim=-1.5, rate=1e-3)["command"]
    assert on - off == pytest.approx(-1.5, rel=1e-12)


def test_pid_output_formula():
    h = BlockHarness(PID)
    sp, ang, rate, integ = 0.05, 0.03, -2e-3, 0.4
    e = sp - ang
    kp, ki = KD * (Z1 + Z2), KD * Z1 * Z2  # C(s) = K_d (s + z1)(s + z2)/s
    expected = kp * e + ki * integ - KD * rate
    got = h.outputs(x=[integ], error=sp - ang, trim=0.0, rate=rate)["command"]
    assert got == pytest.approx(expected, rel=1e-14)
    assert got == pytest.approx(KD * ((Z1 + Z2) * e + Z1 * Z2 * integ - rate), rel=1e-14)
    # negative K_d: a positive error commands negative voltage (positive reaction torque)
    assert h.outputs(x=[0.0], error=1e-3, trim=0.0, rate=0.0)["command"] < 0
    # unclipped: the wheel clips at +-5 V
    assert h.outputs(x=[0.0], error=1.0, trim=0.0, rate=0.0)["command"] == pytest.approx(-152)


def test_pid_matches_cs_on_a_ramp():
    """For a constant setpoint, derivative-on-measurement equals C(s) = K_d (s+z1)(s+z2)/s."""
    h = BlockHarness(PID)
    s0, a = 1e-3, 1e-4  # angle = a t, rate = a
    sim = h.simulate(10.0, dt=0.01, error=lambda t: s0 - a * t, trim=0.0, rate=a)
    t = sim["time"]
    e = s0 - a * t
    integral = s0 * t - a * t**2 / 2
    de = -a
    expected = KD * (de + (Z1 + Z2) * e + Z1 * Z2 * integral)
    np.testing.assert_allclose(sim["state"][:, 0], integral, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(sim["command"], expected, rtol=1e-9, atol=1e-12)
    assert np.max(np.abs(sim["command"])) < 5.0


def test_pid_conditional_integration():
    h = BlockHarness(PID)
    # unsaturated: integrates e
    assert h.derivative(x=[0.0], error=0.01, trim=0.0, rate=0.0)[0] == pytest.approx(0.01)
    # saturated (|u| = 15.2 V > 5 V) and e drives u further out: frozen
    assert h.derivative(x=[0.0], error=0.1, trim=0.0, rate=0.0)[0] == 0.0
    assert h.derivative(x=[0.0], error=-0.1, trim=0.0, rate=0.0)[0] == 0.0
    # saturated by the integral but e pulls back: integrates
    integ = -20.0  # u = -1000 * 3e-4 * -20 = +6 V; e > 0 pushes u negative
    assert h.derivative(x=[integ], error=0.001, trim=0.0, rate=0.0)[0] == pytest.approx(0.001)
    # saturated by the rate term with e of the same sign as the saturation: frozen
    cmd = h.outputs(x=[0.0], error=0.001, trim=0.0, rate=0.01)["command"]
    assert cmd > 5.0  # -1000*(1.52e-4 - 0.01)
    assert h.derivative(x=[0.0], error=0.001, trim=0.0, rate=0.01)[0] == pytest.approx(0.001)
    assert h.derivative(x=[0.0], error=-0.001, trim=0.0, rate=0.01)[0] == 0.0


def test_pid_saturated_integral_does_not_wind_up():
    h = BlockHarness(PID)
    sim = h.simulate(100.0, dt=0.1, error=0.2, trim=0.0, rate=0.0)  # 100 s, 1000 steps
    assert np.all(sim["state"][:, 0] == 0.0)


def test_sensor_gain():
    h = BlockHarness(Sensor)
    assert h.outputs(u=0.3)["y"] == pytest.approx(0.3)
    h2 = BlockHarness(Sensor, ks=2.0)
    np.testing.assert_allclose(h2.outputs(u=[0.1, -0.2, 0.3])["y"], [0.2, -0.4, 0.6])
    hb = BlockHarness(Sensor, scenarios=[{"ks": 1.0}, {"ks": 3.0}])
    np.testing.assert_allclose(hb.outputs(u=[[1.0, 2.0], [1.0, 2.0]])["y"], [[1, 2], [3, 6]])


def test_lagged_sensor_step_response():
    h = BlockHarness(LaggedSensor, ks=2.0, tau_s=0.5, y0=0.1)
    sim = h.simulate(3.0, dt=0.01, u=1.0)
    t = sim["time"]
    expected = 2.0 + (0.1 - 2.0) * np.exp(-t / 0.5)
    np.testing.assert_allclose(sim["y"], expected, rtol=1e-9)
    assert h.derivative(x=[0.1], u=1.0)[0] == pytest.approx((2.0 - 0.1) / 0.5)
    assert math.isclose(h.initial_state()[0], 0.1)


def test_kernels_compile_with_numba(numba_ops):
    check_numba_scalar(PID, x=[0.01], error=0.01, trim=0.0, rate=1e-3)
    check_numba_scalar(PID, x=[0.01], error=0.3, trim=0.0, rate=1e-3)  # anti-windup branch
    check_numba_scalar(Sensor, {"ks": 2.0}, u=0.3)
    check_numba_scalar(Sensor, {"ks": 2.0}, u=[0.3, 0.1, -0.2])
    check_numba_scalar(LaggedSensor, x=[0.2], u=0.3)


def test_batched_equals_per_scenario():
    check_batched(PID, [
        dict(params={}, x=[0.01], inputs=dict(error=0.01, trim=0.0, rate=1e-3)),
        dict(params={"kd": -500.0, "z1": 0.1}, x=[0.0],  # saturated: integration frozen
             inputs=dict(error=0.3, trim=0.0, rate=1e-3)),
        dict(params={"u_limit": 2.0}, x=None,
             inputs=dict(error=-0.02 - 0.01, trim=2.105, rate=-2e-3)),
    ])
    check_batched(Sensor, [
        dict(params={}, inputs=dict(u=[0.3, 0.1, -0.2])),
        dict(params={"ks": 2.0}, inputs=dict(u=[1.0, -2.0, 3.0])),
        dict(params={"ks": -0.5}, inputs=dict(u=[0.0, 4.0, 8.0])),
    ])
    check_batched(Sensor, [dict(params={"ks": k}, inputs=dict(u=v))
                            for k, v in ((1.0, 0.3), (2.0, -1.0), (0.5, 7.0))])
    check_batched(LaggedSensor, [
        dict(params={}, x=[0.2], inputs=dict(u=0.3)),
        dict(params={"ks": 2.0, "tau_s": 0.5}, x=[-1.0], inputs=dict(u=1.0)),
        dict(params={"y0": 0.7}, x=None, inputs=dict(u=-0.4)),
    ])
