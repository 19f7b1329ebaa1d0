"""Tests of the array momentum dump (blocks/array_momentum.py)."""

from __future__ import annotations

import numpy as np
import pytest
from kernel_checks import check_batched, check_numba_scalar

from acsflow.blocks.array_momentum import ArrayMomentumDump
from acsflow.blocks.momentum import MomentumDump
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError

J = 0.0077
S = 1.0 / np.sqrt(3.0)
PYRAMID = [[S, -S, -S, S], [S, S, -S, -S], [S, S, S, S]]
I3 = np.array([17.0, 15.0, 22.0])


def test_orthogonal_array_is_momentum_dump_bit_for_bit():
    rng = np.random.default_rng(2)
    for _ in range(200):
        ref = rng.uniform(-60.0, 60.0, 3)
        params = dict(speed_ref=ref.tolist(), deadband=rng.uniform(0.0, 0.2))
        h = rng.normal(size=3) * 0.4
        w = rng.normal(size=3) * 10.0 ** rng.integers(-5, -1)
        old = BlockHarness(MomentumDump, **params).outputs(momentum=h, rate=w)["torque"]
        new = BlockHarness(ArrayMomentumDump, **params).outputs(momentum=h, rate=w,
                                                                 lost=np.zeros(3))["torque"]
        assert np.array_equal(old, new)


def test_reference_is_the_arrays_total_momentum():
    """H_ref = J·G·clip(Ω_ref, ±ref_max): at H = H_ref and rest the dump is silent; the law
    acts on H − H_ref per body axis."""
    ref = [25.0, 25.0, 40.0, 25.0]  # wheel 3 capped at 30
    h_ref = J * np.asarray(PYRAMID) @ np.array([25.0, 25.0, 30.0, 25.0])
    blk = BlockHarness(ArrayMomentumDump, axes=PYRAMID, speed_ref=ref, damping=0.0)
    assert np.all(blk.outputs(momentum=h_ref, rate=np.zeros(3), lost=np.zeros(3))["torque"]
                  == 0.0)
    off = h_ref + np.array([0.2, -0.15, 0.0])
    np.testing.assert_allclose(blk.outputs(momentum=off, rate=np.zeros(3),
                                           lost=np.zeros(3))["torque"],
                               [-5e-3 * 0.1, 5e-3 * 0.05, 0.0], rtol=1e-9, atol=1e-20)


def test_lost_axis_is_only_despun_slowly():
    """Along the lost direction d the law and the ordinary rate term are gone and the body's
    spin about d is damped at c_l: τ_d = −c_l·(d·I·ω) (bounded); the other axes keep theirs."""
    blk = BlockHarness(ArrayMomentumDump, speed_ref=[25.0, 25.0, 25.0], torque_max=1.0)
    h = J * np.array([25.0, 25.0, 25.0]) + np.array([0.3, 0.0, 0.4])
    w = np.array([1e-4, -2e-4, 5e-3])
    full = blk.outputs(momentum=h, rate=w, lost=np.zeros(3))["torque"]
    lost = blk.outputs(momentum=h, rate=w, lost=[0.0, 0.0, 1.0])["torque"]
    np.testing.assert_array_equal(lost[:2], full[:2])
    assert lost[2] == pytest.approx(-0.01 * 22.0 * 5e-3, rel=1e-12)
    assert full[2] == pytest.approx(-5e-3 * 0.3 - 0.03 * 22.0 * 5e-3, rel=1e-12)
    d = np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0)  # any direction: d·τ = −c_l·d·(I·ω)
    skew = blk.outputs(momentum=h, rate=w, lost=d)["torque"]
    assert skew @ d == pytest.approx(-0.01 * d @ (I3 * w), rel=1e-12)
    np.testing.assert_allclose(skew - (skew @ d) * d, full - (full @ d) * d, rtol=1e-12)


@pytest.mark.parametrize("bad", [{"speed_ref": [25.0, 25.0]}, {"lost_damping": -1.0},
                                 {"axes": [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]],
                                  "speed_ref": [25.0, 25.0, 25.0]}])
def test_bad_params_rejected(bad):
    with pytest.raises(ParamError):
        BlockHarness(ArrayMomentumDump, **bad)


def test_kernels_compile_with_numba(numba_ops):
    check_numba_scalar(ArrayMomentumDump, {"axes": PYRAMID, "speed_ref": [25.0] * 4},
                       momentum=[0.3, -0.2, 0.6], rate=[1e-3, 0.0, -2e-3], lost=[0.0, 0.0, 1.0])


def test_batched_equals_per_scenario():
    check_batched(ArrayMomentumDump, [
        {"params": {"axes": PYRAMID, "speed_ref": [25.0] * 4},
         "inputs": {"momentum": [0.3, -0.2, 0.6], "rate": [1e-3, 0, 0], "lost": [0, 0, 0]}},
        {"params": {"axes": PYRAMID, "speed_ref": [20.0, 25.0, 30.0, 25.0]},
         "inputs": {"momentum": [0.3, -0.2, 0.6], "rate": [1e-3, 0, 0], "lost": [0, 0, 1]}}])
