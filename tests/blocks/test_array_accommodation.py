"""Tests of the accommodation block (blocks/array_accommodation.py, ShortfallCompensation)."""

from __future__ import annotations

import numpy as np
from kernel_checks import check_batched, check_numba_scalar

from acsflow.blocks.array_accommodation import ShortfallCompensation
from acsflow.blocks.wheel import friction_torque, friction_trim
from acsflow.runtime.harness import BlockHarness

S = 1.0 / np.sqrt(3.0)
PYRAMID = np.array([[S, -S, -S, S], [S, S, -S, -S], [S, S, S, S]])
GD, KT = 0.19, 0.029
T = 23.0
TRIM = friction_trim(25.0, T, 0.002, 0.01, KT, GD)  # 2.105 V at 25 rad/s


def healthy(command, speed):
    """The telemetry of healthy wheels that follow ``command`` (V) at ``speed`` (rad/s):
    current G_d·v, reaction torque −(k_t·G_d·v − τ_f(ω))."""
    command, speed = np.asarray(command, float), np.asarray(speed, float)
    torque = -(KT * GD * command - friction_torque(speed, T, 0.002, 0.01))
    return GD * command, torque


def outputs(previous, current, torque, speed, weight=(1.0, 1.0, 1.0, 1.0), **params):
    h = BlockHarness(ShortfallCompensation, axes=PYRAMID.tolist(), temperature_c=[T] * 4,
                     **params)
    return h.outputs(0.0, np.asarray(previous, float), current=current, torque=torque,
                     trim=[TRIM] * 4, weight=list(weight), speed=speed,
                     command=[0.0] * 4)


def test_healthy_wheels_at_their_trim_speed_get_exactly_nothing():
    """Every wheel follows its command at 25 rad/s: no wheel is short and the output is
    0.0 bit for bit (added to the allocation, it changes nothing)."""
    v = [TRIM + 0.7, TRIM - 1.2, TRIM + 0.1, TRIM + 3.0]
    current, torque = healthy(v, [25.0] * 4)
    out = outputs(v, current, torque, [25.0] * 4)
    assert np.all(out["command"] == 0.0) and np.all(out["short"] == 0.0)


def test_a_following_wheel_off_its_trim_speed_corrects_its_own_friction_change():
    """A healthy wheel at 44 rad/s (trim for 25): its command gets (τ_f(44) − τ_f(25))/
    (k_t·G_d) (1.33 V), so it gives the body what the allocation's model asks of it."""
    speed = [44.0, 25.0, 6.0, -3.0]
    v = [TRIM] * 4
    current, torque = healthy(v, speed)
    out = outputs(v, current, torque, speed)
    want = (friction_torque(np.array(speed), T, 0.002, 0.01)
            - friction_torque(25.0, T, 0.002, 0.01)) / (KT * GD)
    assert np.allclose(out["command"], want, rtol=0, atol=1e-12)
    assert abs(want[0] - 1.334) < 0.01 and np.all(out["short"] == 0.0)


def test_a_current_limited_wheel_is_delivered_by_the_other_three():
    """Pyramid, wheel 2 held at 0.05 A (command 2.9 V), decelerating at 25 rad/s: its
    deficit s = (v − t) + τ/(k_t·G_d) goes to wheels 1, 3, 4 with G·c = g_2·s (1e-12) and
    nothing on wheel 2 itself; with the others' commands added, the body torque equals the
    allocation's model −k_t·G_d·G·(v − t)."""
    v = np.array([TRIM + 0.3, TRIM + 0.8, TRIM - 0.4, TRIM + 0.2])
    current, torque = healthy(v, [25.0] * 4)
    current[1] = 0.05
    torque[1] = -(KT * 0.05 - friction_torque(25.0, T, 0.002, 0.01))
    out = outputs(v, current, torque, [25.0] * 4)
    s = (v[1] - TRIM) + torque[1] / (KT * GD)
    assert abs(s - (v[1] - 0.05 / GD)) < 1e-12  # at the trim speed: the current's shortfall
    c = out["command"]
    assert list(out["short"]) == [0.0, 1.0, 0.0, 0.0] and c[1] == 0.0
    assert np.allclose(PYRAMID @ c, PYRAMID[:, 1] * s, rtol=0, atol=1e-12)
    assert np.allclose(c[[0, 2, 3]], [s, s, -s], rtol=0, atol=1e-12)  # g2 = g1 + g3 − g4
    delivered = torque.copy()
    delivered[[0, 2, 3]] -= KT * GD * c[[0, 2, 3]]  # the others follow their added command
    model = -KT * GD * (v - TRIM)
    assert np.allclose(PYRAMID @ delivered, PYRAMID @ model, rtol=0, atol=1e-14)


def test_an_out_wheel_at_the_end_of_its_run_down_asks_nothing():
    """Wheel 2 out (weight 0, held at its trim), stopped where its 0.05 A balances its
    friction (τ = 0): still short, but its deficit (v − t) + τ/(k_t·G_d) is 0: nothing to
    re-allocate; the other three are carriers only."""
    v = np.array([TRIM + 0.3, TRIM, TRIM - 0.4, TRIM + 0.2])
    current, torque = healthy(v, [25.0] * 4)
    current[1], torque[1] = 0.05, 0.0
    out = outputs(v, current, torque, [25.0] * 4, weight=(1.0, 0.0, 1.0, 1.0))
    assert out["short"][1] == 1.0
    assert np.allclose(out["command"], 0.0, rtol=0, atol=1e-12)


def test_two_short_wheels_leave_two_carriers_and_the_lost_direction_dropped():
    """Wheels 1 and 2 short: wheels 3 and 4 carry what they can, G·c is the missing body
    demand without its component along the direction g3 x g4 that two wheels cannot torque."""
    v = np.array([TRIM + 1.0, TRIM + 0.5, TRIM, TRIM])
    current, torque = healthy(v, [25.0] * 4)
    current[:2] = [0.1, 0.2]
    torque[:2] = -(KT * current[:2] - friction_torque(25.0, T, 0.002, 0.01))
    out = outputs(v, current, torque, [25.0] * 4)
    s = (v[:2] - TRIM) + torque[:2] / (KT * GD)
    missing = PYRAMID[:, :2] @ s
    d = np.cross(PYRAMID[:, 2], PYRAMID[:, 3])
    d /= np.linalg.norm(d)
    assert list(out["short"]) == [1.0, 1.0, 0.0, 0.0] and np.all(out["command"][:2] == 0.0)
    assert np.allclose(PYRAMID @ out["command"], missing - (missing @ d) * d, rtol=0,
                       atol=1e-12)


def test_disabled_is_zero_and_the_state_is_the_clipped_command():
    v = [TRIM + 1.0, TRIM, TRIM, TRIM]
    current, torque = healthy(v, [25.0] * 4)
    current[0] = 0.05
    out = outputs(v, current, torque, [30.0] * 4, enabled=False)
    assert np.all(out["command"] == 0.0) and np.all(out["short"] == 0.0)
    h = BlockHarness(ShortfallCompensation, axes=PYRAMID.tolist(), temperature_c=[T] * 4)
    x = h.update(0.0, np.zeros(4), None, command=[7.0, -6.0, 1.0, 0.0], current=[0.0] * 4,
                 torque=[0.0] * 4, trim=[TRIM] * 4, weight=[1.0] * 4, speed=[25.0] * 4)
    assert list(x) == [5.0, -5.0, 1.0, 0.0]


def test_kernels_compile_and_batch(numba_ops):
    inputs = dict(command=[TRIM] * 4, current=[0.05, 0.4, 0.4, 0.4], torque=[0.01, 0, 0, 0],
                  trim=[TRIM] * 4, weight=[1.0] * 4, speed=[25.0, 30.0, 20.0, 25.0])
    pyramid = {"axes": PYRAMID.tolist(), "temperature_c": [T] * 4}
    check_numba_scalar(ShortfallCompensation, pyramid, x=[TRIM] * 4, **inputs)
    check_batched(ShortfallCompensation, [
        {"params": pyramid, "inputs": inputs, "x": [TRIM] * 4},
        {"params": {**pyramid, "enabled": False}, "inputs": inputs}])
