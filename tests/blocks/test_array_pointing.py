"""Tests of the pointing block (blocks/array_pointing.py) against scipy's rotations."""

from __future__ import annotations

import numpy as np
import pytest
from kernel_checks import check_batched, check_numba_scalar
from scipy.spatial.transform import Rotation

from acsflow.blocks.array_pointing import PointingError
from acsflow.runtime.harness import BlockHarness


def angle(a, b):
    return np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b)


def run(e, lost):
    return BlockHarness(PointingError).outputs(error_in=e, lost=lost)


def test_without_a_lost_axis_the_error_passes_bit_for_bit():
    rng = np.random.default_rng(4)
    for _ in range(50):
        e = rng.normal(size=3) * 10.0 ** rng.integers(-8, 0)
        out = run(e, np.zeros(3))
        assert np.array_equal(out["error"], e) and out["pointing_lost"] == 0.0


def test_pointing_is_the_angle_of_each_body_axis_from_its_command():
    """Body3Axis.error e is the rotation vector of q_e⁻¹ (q_e: body -> commanded frame), so
    the actual axis i is R(−e)·e_i in commanded axes: its angle from e_i, for any e."""
    rng = np.random.default_rng(8)
    for _ in range(50):
        e = rng.normal(size=3)
        e *= rng.uniform(0.0, np.pi) / np.linalg.norm(e)
        r = Rotation.from_rotvec(-e)
        want = [angle(v, r.apply(v)) for v in np.eye(3)]
        np.testing.assert_allclose(run(e, np.zeros(3))["pointing"], want, atol=1e-12)
    spin = run([0.0, 0.0, -2.5], np.zeros(3))["pointing"]  # 143 deg about z alone
    np.testing.assert_allclose(spin, [2.5, 2.5, 0.0], atol=1e-12)


@pytest.mark.parametrize("d", [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.6, 0.0, 0.8]])
def test_swing_error_points_the_lost_axis_and_ignores_the_twist(d):
    """With q_e = T⊗S (T about d, S about an axis ⊥ d): the error is −rotvec(S), ⊥ d; turning
    the body by it leaves a pure twist about d (d then points at its command), and its angle
    is pointing_lost, the angle of d from its command; a pure twist gives 0."""
    d = np.asarray(d)
    rng = np.random.default_rng(9)
    for _ in range(30):
        e = rng.normal(size=3)
        e *= rng.uniform(0.0, 3.0) / np.linalg.norm(e)
        out = run(e, d)
        s = out["error"]
        assert abs(s @ d) < 1e-12
        r_e, r_s = Rotation.from_rotvec(-e), Rotation.from_rotvec(-s)
        assert angle(d, r_s.apply(d)) == pytest.approx(angle(d, r_e.apply(d)), abs=1e-12)
        twist = r_e * r_s.inv()
        np.testing.assert_allclose(twist.apply(d), d, atol=1e-12)  # the rest is about d
        assert out["pointing_lost"] == pytest.approx(np.linalg.norm(s), abs=1e-12)
        assert out["pointing_lost"] == pytest.approx(angle(d, r_e.apply(d)), abs=1e-12)
    twist_only = run(-2.0 * d, d)
    assert np.max(np.abs(twist_only["error"])) < 1e-15 and twist_only["pointing_lost"] < 1e-15


def test_kernels_compile_with_numba(numba_ops):
    check_numba_scalar(PointingError, error_in=[0.1, -0.2, 0.3], lost=[0.0, 0.0, 1.0])
    check_numba_scalar(PointingError, error_in=[0.1, -0.2, 0.3], lost=[0.0, 0.0, 0.0])


def test_batched_equals_per_scenario():
    check_batched(PointingError, [{"inputs": {"error_in": [0.1, -0.2, 0.3], "lost": [0, 0, 1]}},
                                  {"inputs": {"error_in": [0.1, -0.2, 0.3], "lost": [0, 0, 0]}}])
