"""Tests of the torque allocation and null-space steering blocks (blocks/array_allocation.py)."""

from __future__ import annotations

import numpy as np
import pytest
from kernel_checks import check_batched, check_numba_scalar

from acsflow.blocks.array_allocation import (
    NullSpaceSteering,
    TorqueAllocation,
    allocation_matrix,
    gram_pinv,
)
from acsflow.runtime.harness import BlockHarness

K_TAU = 0.029 * 0.19  # k_t*G_d, N*m per V of command above the trim
S = 1.0 / np.sqrt(3.0)
PYRAMID = [[S, -S, -S, S], [S, S, -S, -S], [S, S, S, S]]
SKEW = [[1.0, 0.0, 0.0, S], [0.0, 1.0, 0.0, S], [0.0, 0.0, 1.0, S]]


def random_axes(rng, n):
    """Random unit spin axes of a usable array (condition number of G below 4)."""
    while True:
        g = rng.normal(size=(3, n))
        g = g / np.linalg.norm(g, axis=0)
        if np.linalg.cond(g) < 4.0:
            return g.tolist()


def allocate(axes, demand, trim, weight, null=None):
    n = np.shape(axes)[1]
    out = BlockHarness(TorqueAllocation, axes=axes).outputs(
        demand=demand, trim=trim, weight=weight, null=np.zeros(n) if null is None else null)
    return out["command"], out["axis_trim"]


@pytest.mark.parametrize("n", [3, 4, 5, 6])
def test_body_torque_is_the_demand_when_nothing_saturates(n):
    """G·(v − t) = u − G·t (the PIDs' deviation from the axis trim) to 1e-12 V, i.e. the
    body torque k_t·G_d·G·(v − t) equals the demanded one to < 1e-14 N·m, for random
    geometries, weights, trims and demands; v is the weighted minimum-norm solution."""
    rng = np.random.default_rng(n)
    for _ in range(20):
        g = np.asarray(random_axes(rng, n))
        w = rng.uniform(0.2, 1.0, n)
        t, u = rng.uniform(-2.5, 2.5, n), rng.uniform(-5.0, 5.0, 3)
        v, axis_trim = allocate(g.tolist(), u, t, w)
        np.testing.assert_allclose(axis_trim, g @ t, rtol=0, atol=1e-14)
        assert np.max(np.abs(g @ (v - t) - (u - g @ t))) < 1e-12
        assert np.max(np.abs(K_TAU * (g @ (v - t)) - K_TAU * (u - g @ t))) < 1e-14
        # independent: the weighted minimum-norm solution by numpy's SVD pseudo-inverse
        root = np.sqrt(w)
        want = root * (np.linalg.pinv(g * root) @ (u - g @ t))
        np.testing.assert_allclose(v - t, want, rtol=0, atol=1e-12)


def test_orthogonal_array_passes_the_pid_commands_bit_for_bit():
    rng = np.random.default_rng(1)
    for _ in range(50):
        u = rng.normal(size=3) * 10.0 ** rng.integers(-6, 2, size=3)
        t = rng.normal(size=3)
        v, axis_trim = allocate(np.eye(3).tolist(), u, t, np.ones(3))
        assert np.array_equal(v, u) and np.array_equal(axis_trim, t)
    assert np.array_equal(allocation_matrix(np.eye(3), np.ones(3)), np.eye(3))


def test_a_wheel_of_weight_zero_is_out():
    """The out wheel stays at its trim; the others alone give the demand."""
    rng = np.random.default_rng(7)
    t, u = rng.uniform(1.5, 2.5, 4), np.array([1.0, -2.0, 0.5])
    for out in range(4):
        w = np.ones(4)
        w[out] = 0.0
        v, _ = allocate(PYRAMID, u, t, w)
        assert abs(v[out] - t[out]) < 1e-15
        g = np.asarray(PYRAMID)
        assert np.max(np.abs(g @ (v - t) - (u - g @ t))) < 1e-12


def test_derated_wheel_takes_a_smaller_share():
    t, u = np.full(4, 2.1), np.array([0.0, 0.0, 3.0])
    full, _ = allocate(PYRAMID, u, t, np.ones(4))
    derated, _ = allocate(PYRAMID, u, t, [1.0, 0.3, 1.0, 1.0])
    assert abs(derated[1] - t[1]) < 0.7 * abs(full[1] - t[1])
    assert np.all(np.abs(derated - t)[[0, 2]] > np.abs(full - t)[[0, 2]])  # they take it up


def test_three_wheels_one_out_drops_the_lost_axis():
    """3 orthogonal wheels, yaw out: roll and pitch exact, nothing asked of the yaw wheel."""
    t, u = np.array([2.0, 2.1, 2.2]), np.array([1.0, -0.5, 4.0])
    v, axis_trim = allocate(np.eye(3).tolist(), u, t, [1.0, 1.0, 0.0])
    np.testing.assert_allclose(v, [u[0], u[1], t[2]], rtol=0, atol=1e-15)
    m = np.diag([1.0, 1.0, 0.0])
    np.testing.assert_allclose(gram_pinv(m), np.linalg.pinv(m), atol=1e-15)


def test_gram_pinv_matches_numpy_at_every_rank():
    rng = np.random.default_rng(5)
    for rank in (1, 2, 3):
        for _ in range(10):
            b = rng.normal(size=(3, rank))
            m = b @ b.T
            np.testing.assert_allclose(gram_pinv(m), np.linalg.pinv(m, rcond=1e-10),
                                       rtol=1e-9, atol=1e-9 * np.abs(np.linalg.pinv(m)).max())


@pytest.mark.parametrize("axes", [PYRAMID, SKEW])
def test_null_space_command_makes_no_body_torque(axes):
    """|G·n| < 1e-12 V (k_t·G_d·|G·n| < 1e-14 N·m) for any speeds; n = −k·P·(Ω − Ω_ref)
    with P the orthogonal projector on null(G) while unsaturated (all wheels healthy)."""
    g = np.asarray(axes)
    rng = np.random.default_rng(11)
    h = BlockHarness(NullSpaceSteering, axes=axes, speed_ref=[25.0] * 4, command_max=100.0)
    p = np.eye(4) - g.T @ np.linalg.inv(g @ g.T) @ g
    for _ in range(20):
        speed = rng.uniform(-60.0, 60.0, 4)
        n = h.outputs(speed=speed, weight=np.ones(4))["command"]
        assert np.max(np.abs(g @ n)) < 1e-12
        np.testing.assert_allclose(n, -0.014 * p @ (speed - 25.0), rtol=1e-12, atol=1e-14)
        derated = h.outputs(speed=speed, weight=rng.uniform(0.3, 1.0, 4))["command"]
        assert np.max(np.abs(g @ derated)) < 1e-12
    # and through the allocation: adding it leaves G·(v − t) unchanged to 1e-12
    t, u = np.full(4, 2.1), np.array([0.3, -0.2, 1.0])
    n = h.outputs(speed=[10.0, 40.0, 25.0, 30.0], weight=np.ones(4))["command"]
    with_n, _ = allocate(axes, u, t, np.ones(4), n)
    without, _ = allocate(axes, u, t, np.ones(4))
    assert np.max(np.abs(K_TAU * g @ (with_n - without))) < 1e-14


def test_null_space_steering_leaves_out_wheels_and_is_zero_without_a_null_space():
    h = BlockHarness(NullSpaceSteering, axes=PYRAMID, speed_ref=[25.0] * 4)
    n = h.outputs(speed=[5.0, 40.0, 25.0, 30.0], weight=[1.0, 0.0, 1.0, 1.0])["command"]
    assert np.max(np.abs(n)) < 1e-15  # three independent wheels left: no null space
    speed = np.array([-40.0, 60.0, 25.0, 30.0])
    full = h.outputs(speed=speed, weight=np.ones(4))["command"]
    g = np.asarray(PYRAMID)
    p = np.eye(4) - g.T @ np.linalg.inv(g @ g.T) @ g
    np.testing.assert_allclose(full, p @ np.clip(-0.014 * (speed - 25.0), -0.5, 0.5),
                               rtol=1e-12)  # each wheel's ask bounded by command_max
    three = BlockHarness(NullSpaceSteering, axes=np.eye(3).tolist())
    assert np.max(np.abs(three.outputs(speed=[5.0, 60.0, -3.0], weight=np.ones(3))["command"])) \
        < 1e-15


def test_null_space_steering_drives_the_speeds_to_the_bias():
    """Ω' = k_t·G_d/J·n (motor torque only): the null-space part of Ω − Ω_ref decays with the
    100-s time constant and the range part (the body's momentum) stays."""
    g = np.asarray(PYRAMID)
    h = BlockHarness(NullSpaceSteering, axes=PYRAMID, speed_ref=[25.0] * 4, command_max=10.0)
    speed = np.array([25.0, 25.0, 25.0, 25.0]) + 8.0 * np.array([1.0, -1.0, 1.0, -1.0])
    dt = 1.0
    for _ in range(100):
        speed = speed + dt * K_TAU / 0.0077 * h.outputs(speed=speed, weight=np.ones(4))["command"]
    np.testing.assert_allclose(g @ speed, g @ np.full(4, 25.0), atol=1e-10)
    err = (speed - 25.0) @ np.array([1.0, -1.0, 1.0, -1.0]) / 4.0
    assert err == pytest.approx(8.0 * (1.0 - K_TAU * 0.014 / 0.0077) ** 100, rel=1e-9)
    assert 8.0 * np.exp(-1.0) * 0.97 < err < 8.0 * np.exp(-1.0) * 1.03


def test_kernels_compile_with_numba(numba_ops):
    check_numba_scalar(TorqueAllocation, {"axes": PYRAMID}, demand=[0.1, -0.2, 3.0],
                       trim=[2.1, 2.0, 2.2, 2.1], weight=[1.0, 0.0, 0.5, 1.0],
                       null=[0.01, 0.0, 0.01, -0.02])
    check_numba_scalar(TorqueAllocation, {"axes": np.eye(3).tolist()}, demand=[0.1, -0.2, 3.0],
                       trim=[2.1, 2.0, 2.2], weight=[1.0, 0.0, 1.0], null=[0.0, 0.0, 0.0])
    check_numba_scalar(NullSpaceSteering, {"axes": SKEW, "speed_ref": [25.0] * 4},
                       speed=[20.0, 30.0, 25.0, 10.0], weight=[1.0, 1.0, 0.7, 1.0])


def test_batched_equals_per_scenario():
    common = dict(demand=[0.1, -0.2, 3.0], trim=[2.1, 2.0, 2.2, 2.1], null=[0.0] * 4)
    check_batched(TorqueAllocation, [
        {"params": {"axes": PYRAMID}, "inputs": {**common, "weight": [1.0, 1.0, 1.0, 1.0]}},
        {"params": {"axes": SKEW}, "inputs": {**common, "weight": [1.0, 0.0, 1.0, 1.0]}}])
    check_batched(NullSpaceSteering, [
        {"params": {"axes": PYRAMID, "speed_ref": [25.0] * 4},
         "inputs": {"speed": [20.0, 30.0, 25.0, 10.0], "weight": [1.0] * 4}},
        {"params": {"axes": SKEW, "speed_ref": [25.0] * 4},
         "inputs": {"speed": [20.0, 30.0, 25.0, 10.0], "weight": [1.0] * 4}}])
