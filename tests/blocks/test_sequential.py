"""CusumDecision against the CUSUM recursion's closed forms and Siegmund's ARL formula."""

import math

import numpy as np
import pytest

from acsflow.blocks.sequential import CusumDecision
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError

PERIOD = 6.0
BAND = {"upper": 3e-6, "lower": -1e-6}  # centre 1e-6, half-width 2e-6 N*m


def residual(z):
    """The residual that is ``z`` half-widths from the band's centre."""
    return 1e-6 + 2e-6 * z


def run(h, zs, band=BAND):
    x = h.initial_state()
    outs = []
    for i, z in enumerate(zs):
        t = i * PERIOD
        inputs = {"residual": residual(z), **band}
        outs.append(h.outputs(t, x, **inputs))
        x = h.update(t, x, **inputs)
    return outs


def test_constant_shift_alarms_after_ceil_h_over_excess_samples():
    # z = k + d from sample 10 on: g grows by d per sample, so the alarm comes at the
    # sample where n*d >= h, i.e. n = ceil(h/d), and the onset estimate is sample 10.
    k, hh, d = 0.5, 4.0, 1.5
    zs = [0.0] * 10 + [k + d] * 10
    outs = run(BlockHarness(CusumDecision, k=k, h=hh), zs)
    first = next(i for i, o in enumerate(outs) if o["flag"] == 1.0)
    assert first == 10 + math.ceil(hh / d) - 1
    assert outs[first]["onset_min"] == pytest.approx(10 * PERIOD / 60.0)
    assert outs[first]["shift"] == pytest.approx(k + d)
    assert all(o["flag"] == 0.0 and o["onset_min"] == -1.0 for o in outs[:first])
    # the statistic: (n + 1)·d after the (n + 1)-th sample of the shift, capped at 1.5 h
    stats = [o["statistic"] for o in outs]
    assert stats[:10] == [0.0] * 10
    np.testing.assert_allclose(stats[10:], np.minimum(d * np.arange(1, 11), 1.5 * hh))


def test_statistic_is_the_larger_side():
    outs = run(BlockHarness(CusumDecision, k=0.5, h=100.0), [-2.0] * 3 + [1.0])
    np.testing.assert_allclose([o["statistic"] for o in outs], [1.5, 3.0, 4.5, 3.0])  # g⁻ - 1 - k



def test_samples_before_start_neither_count_nor_flag():
    """start_s = 2 samples: a large z before it leaves no trace; from it on, the closed form."""
    outs = run(BlockHarness(CusumDecision, k=0.5, h=4.0, start_s=2 * PERIOD),
               [50.0, 50.0] + [2.0] * 3)
    assert [o["flag"] for o in outs] == [0.0, 0.0, 0.0, 0.0, 1.0]  # 1.5 per sample from 2
    np.testing.assert_allclose([o["statistic"] for o in outs], [0.0, 0.0, 1.5, 3.0, 4.5])

CLASSES = {"medium_at": 6e-6, "large_at": 2e-5}
"""Torque deficits [N*m] of 3 and 10 half-widths of BAND."""


def test_negative_shift_is_signed_and_classed_by_its_torque_deficit():
    # deficit = |shift| * half-width: 20 x 2e-6 = 4e-5 N*m >= large_at
    zs = [0.0] * 5 + [-20.0] * 3
    outs = run(BlockHarness(CusumDecision, k=0.5, h=4.0, **CLASSES), zs)
    o = outs[5]  # one sample of -20 half-widths: g- = 19.5 >= 4 at once
    assert o["flag"] == 1.0 and o["shift"] == pytest.approx(-20.0) and o["severity"] == 3.0
    small = run(BlockHarness(CusumDecision, k=0.5, h=4.0, **CLASSES), [1.5] * 6)[-1]
    assert small["flag"] == 1.0 and small["severity"] == 1.0  # 3e-6 N*m
    medium = run(BlockHarness(CusumDecision, k=0.5, h=4.0, **CLASSES), [4.0] * 3)[-1]
    assert medium["flag"] == 1.0 and medium["severity"] == 2.0  # 8e-6 N*m
    scaled = run(BlockHarness(CusumDecision, k=0.5, h=4.0, scale=3.0, **CLASSES), [4.0] * 3)
    assert scaled[-1]["severity"] == 3.0  # 2.4e-5 N*m per the residual's unit x 3


def test_flag_drops_within_the_cap_after_removal():
    # Capped at cap*h = 6: after the shift ends (z = 0), g falls by k = 0.5 per sample, so
    # it is below h = 4 after ceil((6 - 4)/0.5) + 1 = 5 samples.
    zs = [30.0] * 20 + [0.0] * 10
    outs = run(BlockHarness(CusumDecision, k=0.5, h=4.0, cap=1.5), zs)
    flags = [o["flag"] for o in outs]
    assert flags[19] == 1.0
    assert flags[20:24] == [1.0] * 4 and flags[24] == 0.0


def test_band_shape_is_followed():
    # The same residual is inside a wide band and far outside a narrow one.
    h = BlockHarness(CusumDecision, k=0.5, h=4.0)
    wide = run(h, [0.0] * 5, band={"upper": 1.0, "lower": -1.0})
    x = h.initial_state()
    narrow = h.outputs(0.0, x, residual=1e-3, upper=1e-5, lower=-1e-5)
    assert all(o["flag"] == 0.0 for o in wide) and narrow["flag"] == 1.0


def siegmund_arl(delta, h, k):
    """Siegmund's approximation of a one-sided CUSUM's average run length for N(delta, 1)
    increments, drift k, threshold h: (exp(-2 D b) + 2 D b - 1)/(2 D^2), D = delta - k,
    b = h + 1.166."""
    dd, b = delta - k, h + 1.166
    if abs(dd) < 1e-12:
        return b * b
    return (math.exp(-2 * dd * b) + 2 * dd * b - 1) / (2 * dd * dd)


def test_in_control_run_length_matches_siegmund():
    # Two-sided, N(0, 1) evidence: 1/ARL = 2/ARL_one (symmetric). h = 2, k = 0.5 gives
    # ARL ~ 19.3 samples: 400 scenarios batched, 400 samples each, every alarm restarts.
    k, hh, b, n = 0.5, 2.0, 400, 400
    h = BlockHarness(CusumDecision, scenarios=[{"k": k, "h": hh, "cap": 1.0}] * b)
    rng = np.random.default_rng(7)
    x = h.initial_state()
    alarms = 0
    for i in range(n):
        z = rng.standard_normal(b)
        inputs = {"residual": residual(z), "upper": np.full(b, 3e-6), "lower": np.full(b, -1e-6)}
        out = h.outputs(i * PERIOD, x, **inputs)
        x = h.update(i * PERIOD, x, **inputs)
        hit = out["flag"] == 1.0
        alarms += int(hit.sum())
        x[hit] = 0.0  # restart after each alarm (the run-length experiment)
    arl = b * n / alarms
    want = siegmund_arl(0.0, hh, k) / 2
    assert arl == pytest.approx(want, rel=0.15)


def test_large_at_must_exceed_medium_at():
    with pytest.raises(ParamError):
        BlockHarness(CusumDecision, medium_at=5.0, large_at=2.0)


@pytest.mark.parametrize(
    ("x", "z"),
    [(None, 0.0), ([3.0, 5.0, 5.5, 0.0, 0.0, 0.0], 2.0), ([0.0, 0.0, 0.0, 5.9, 3.0, 12.0], -40.0)],
    ids=["empty", "rising", "negative-large"],
)
def test_cusum_compiles_with_numba(x, z, check_numba):
    check_numba(CusumDecision, {"k": 0.5, "h": 4.0}, {"residual": residual(z), **BAND}, x=x,
                t=600.0)


def test_batch_equals_three_scenarios(check_batch):
    check_batch(CusumDecision, [{"k": 0.5}, {"k": 1.0, "h": 2.0}, {"cap": 2.0}],
                [{"residual": residual(z), **BAND} for z in (3.0, -9.0, 0.2)],
                x=[[3.0, 5.0, 5.5, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0, 1.0, 1.5],
                   [0.0] * 6], t=600.0)
