"""Tests of the momentum-dumping block."""

from __future__ import annotations

import numpy as np
import pytest
from kernel_checks import check_batched, check_numba_scalar

from acsflow.blocks._core import DOC_SECTIONS
from acsflow.blocks.momentum import MomentumDump
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError

J = 0.0077


def test_docstring_and_feedthrough():
    for section in DOC_SECTIONS:
        assert f"\n    {section}\n    {'-' * len(section)}\n" in MomentumDump.__doc__, section
    assert "type: MomentumDump" in MomentumDump.__doc__ and "[R]" in MomentumDump.__doc__
    h = BlockHarness(MomentumDump)
    assert h.feedthrough(momentum=[0.3, 0.1, 0.2]) == h.declared_feedthrough() == {
        "torque": {"momentum"}}


@pytest.mark.parametrize("bad", [{"gain": -1.0}, {"torque_max": -1e-4}, {"speed_ref": [25.0]},
                                 {"enabled": 3}, {"wheel_inertia": 0.0}])
def test_bad_params_rejected(bad):
    with pytest.raises(ParamError):
        BlockHarness(MomentumDump, **bad)


def test_law_and_bound():
    """τ = clip(−k dz(H − J Ω_ref, δ), ±τ_max) per axis; off when disabled."""
    h = BlockHarness(MomentumDump, speed_ref=[25.0, -25.0, 0.5])
    ref = J * np.array([25.0, -25.0, 0.5])
    inside = ref + np.array([0.049, -0.03, 0.0])  # within the 0.05 N*m*s dead zone
    assert np.all(h.outputs(momentum=inside)["torque"] == 0.0)
    small = ref + np.array([0.06, -0.07, 0.05])
    np.testing.assert_allclose(h.outputs(momentum=small)["torque"], [-5e-5, 1e-4, 0.0],
                               rtol=1e-9, atol=1e-20)
    big = ref + np.array([1.0, -1.0, 0.1])
    np.testing.assert_allclose(h.outputs(momentum=big)["torque"], [-5e-4, 5e-4, -2.5e-4],
                               rtol=1e-9)
    off = BlockHarness(MomentumDump, enabled=False)
    assert np.all(off.outputs(momentum=big)["torque"] == 0.0)


def test_relaxes_a_held_wheel_against_a_sustained_torque():
    """A held body: dH/dt = τ_e + τ_d. H drifts at τ_e through the dead zone δ, then relaxes
    to J Ω_ref + sgn(τ_e)(δ + |τ_e|/k) with time constant 1/k (closed form, unsaturated):
    (δ + τ_e/k)/J = 9.1 rad/s off Ω_ref at 1e-4 N·m."""
    k, d, tau_e = 5e-3, 0.05, np.array([1e-4, -1e-4, 5e-5])
    h = BlockHarness(MomentumDump)
    ref = J * 25.0
    hm = np.full(3, ref)
    dt, n = 0.5, 12000
    for _ in range(n):  # explicit Euler, dt·k = 0.0025
        hm = hm + dt * (tau_e + h.outputs(momentum=hm)["torque"])
    t_in = d / np.abs(tau_e)  # when H leaves the dead zone
    want = ref + np.sign(tau_e) * (d + np.abs(tau_e) / k * (1.0 - np.exp(-k * (n * dt - t_in))))
    np.testing.assert_allclose(hm, want, rtol=2e-3 * np.max(np.abs(tau_e / k)) / ref)
    assert (d + tau_e[0] / k) / J == pytest.approx(9.091, abs=1e-3)


def test_compiles_and_batches(numba_ops):
    check_numba_scalar(MomentumDump, {"speed_ref": [20.0, -25.0, 30.0]}, momentum=[0.3, 0.1, 0.2])
    check_batched(MomentumDump, [
        dict(params={}, inputs=dict(momentum=[0.3, 0.1, 0.2])),
        dict(params={"gain": 1e-2, "torque_max": 1e-4}, inputs=dict(momentum=[0.0, 0.2, 0.19])),
        dict(params={"enabled": False}, inputs=dict(momentum=[0.3, 0.1, 0.2])),
    ])
