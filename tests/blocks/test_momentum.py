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
    assert h.feedthrough(momentum=[0.3, 0.1, 0.2], rate=[1e-3, 0, 0]) == \
        h.declared_feedthrough() == {"torque": {"momentum", "rate"}}


@pytest.mark.parametrize("bad", [{"gain": -1.0}, {"torque_max": -1e-4}, {"speed_ref": [25.0]},
                                 {"enabled": 3}, {"wheel_inertia": 0.0},
                                 {"damping": -0.1}, {"inertia": [17.0, 0.0, 22.0]}])
def test_bad_params_rejected(bad):
    with pytest.raises(ParamError):
        BlockHarness(MomentumDump, **bad)


def test_law_and_bound():
    """τ = clip(−k dz(H − J Ω_ref, δ), ±τ_max) per axis at rest; off when disabled."""
    h = BlockHarness(MomentumDump, speed_ref=[25.0, -25.0, 0.5], damping=0.0, deadband=0.05)
    ref = J * np.array([25.0, -25.0, 0.5])
    inside = ref + np.array([0.049, -0.03, 0.0])  # within the 0.05 N*m*s dead zone
    rest = [0.0, 0.0, 0.0]
    assert np.all(h.outputs(momentum=inside, rate=rest)["torque"] == 0.0)
    small = ref + np.array([0.06, -0.07, 0.05])
    np.testing.assert_allclose(h.outputs(momentum=small, rate=rest)["torque"], [-5e-5, 1e-4, 0.0],
                               rtol=1e-9, atol=1e-20)
    big = ref + np.array([1.0, -1.0, 0.1])
    np.testing.assert_allclose(h.outputs(momentum=big, rate=rest)["torque"], [-5e-4, 5e-4, -2.5e-4],
                               rtol=1e-9)
    off = BlockHarness(MomentumDump, enabled=False)
    assert np.all(off.outputs(momentum=big, rate=[1e-2, 1e-2, 1e-2])["torque"] == 0.0)


def test_reference_capped_at_ref_max():
    """Ω_ref = clip(speed_ref, ±ref_max): a wheel started at ±60 rad/s is held near ±30."""
    h = BlockHarness(MomentumDump, speed_ref=[60.0, -45.0, 20.0], damping=0.0, deadband=0.05)
    at_cap = J * np.array([30.0, -30.0, 20.0]) + np.array([0.06, -0.06, 0.0])
    np.testing.assert_allclose(h.outputs(momentum=at_cap, rate=[0.0, 0.0, 0.0])["torque"],
                               [-5e-5, 5e-5, 0.0], rtol=1e-9, atol=1e-20)
    wide = BlockHarness(MomentumDump, speed_ref=[60.0, -45.0, 20.0], damping=0.0,
                        deadband=0.05, ref_max=100.0)
    at_start = J * np.array([60.0, -45.0, 20.0])
    assert np.all(wide.outputs(momentum=at_start, rate=[0.0, 0.0, 0.0])["torque"] == 0.0)
    with pytest.raises(ParamError):
        BlockHarness(MomentumDump, ref_max=0.0)


def test_rate_damping_law_and_bound():
    """The safe-mode term −c·I·ω adds to the momentum law inside the same bound."""
    h = BlockHarness(MomentumDump, damping=0.01, deadband=0.05)  # I = [17, 15, 22]
    ref = J * 25.0 * np.ones(3)
    w = np.array([1e-3, -2e-4, 3e-3])
    np.testing.assert_allclose(h.outputs(momentum=ref, rate=w)["torque"],
                               [-1.7e-4, 3e-5, -5e-4], rtol=1e-12)  # 6.6e-4 clipped
    both = ref + np.array([0.06, 0.0, 0.0])
    np.testing.assert_allclose(h.outputs(momentum=both, rate=w)["torque"][0],
                               -5e-5 - 1.7e-4, rtol=1e-12)


def test_rate_damping_stops_a_drifting_body():
    """A body turning at ω0 with its wheel unable to act (H at the reference, so only the rate
    term acts): I dω/dt = τ_d. Saturated, ω falls linearly at τ_max/I until c·I·ω = τ_max,
    then decays as exp(−c t): the closed form, and the angle it turns, ∫ω dt."""
    c, tmax, inertia = 0.03, 5e-4, 22.0
    h = BlockHarness(MomentumDump, damping=c)
    ref = J * 25.0 * np.ones(3)
    w0 = 2.8e-3  # the 1 -> 0.3 A fault's drift (ΔH ≈ 0.06 N·m·s on 22 kg·m²)
    def f(v):
        return h.outputs(momentum=ref, rate=[0.0, 0.0, v])["torque"][2] / inertia

    w, angle, dt = w0, 0.0, 0.05
    for _ in range(int(600 / dt)):  # RK2 (midpoint) on the scalar ODE
        mid = w + 0.5 * dt * f(w)
        angle += dt * mid
        w += dt * f(mid)
    w_sat = tmax / (c * inertia)
    t_sat = (w0 - w_sat) * inertia / tmax
    want_angle = (w0 + w_sat) / 2 * t_sat + w_sat / c * (1.0 - np.exp(-c * (600 - t_sat)))
    want_w = w_sat * np.exp(-c * (600 - t_sat))
    assert w == pytest.approx(want_w, rel=1e-4)
    assert angle == pytest.approx(want_angle, rel=1e-4)


def test_relaxes_a_held_wheel_against_a_sustained_torque():
    """A held body: dH/dt = τ_e + τ_d. H drifts at τ_e through the dead zone δ, then relaxes
    to J Ω_ref + sgn(τ_e)(δ + |τ_e|/k) with time constant 1/k (closed form, unsaturated):
    (δ + τ_e/k)/J = 9.1 rad/s off Ω_ref at 1e-4 N·m."""
    k, d, tau_e = 5e-3, 0.05, np.array([1e-4, -1e-4, 5e-5])
    h = BlockHarness(MomentumDump, deadband=d)
    ref = J * 25.0
    hm = np.full(3, ref)
    dt, n = 0.5, 12000
    for _ in range(n):  # explicit Euler, dt·k = 0.0025
        hm = hm + dt * (tau_e + h.outputs(momentum=hm, rate=[0.0, 0.0, 0.0])["torque"])
    t_in = d / np.abs(tau_e)  # when H leaves the dead zone
    want = ref + np.sign(tau_e) * (d + np.abs(tau_e) / k * (1.0 - np.exp(-k * (n * dt - t_in))))
    np.testing.assert_allclose(hm, want, rtol=2e-3 * np.max(np.abs(tau_e / k)) / ref)
    assert (d + tau_e[0] / k) / J == pytest.approx(9.091, abs=1e-3)


def test_compiles_and_batches(numba_ops):
    check_numba_scalar(MomentumDump, {"speed_ref": [20.0, -25.0, 30.0]}, momentum=[0.3, 0.1, 0.2],
                       rate=[1e-3, -1e-4, 0.0])
    check_batched(MomentumDump, [
        dict(params={}, inputs=dict(momentum=[0.3, 0.1, 0.2], rate=[1e-3, 0.0, -2e-4])),
        dict(params={"gain": 1e-2, "torque_max": 1e-4},
             inputs=dict(momentum=[0.0, 0.2, 0.19], rate=[0.0, 1e-3, 0.0])),
        dict(params={"enabled": False}, inputs=dict(momentum=[0.3, 0.1, 0.2], rate=[1e-3] * 3)),
    ])
