"""Tests of the disturbance and schedule sources."""

from __future__ import annotations

import math

import numpy as np
import pytest
from kernel_checks import check_batched, check_numba_scalar

from acsflow.blocks import environment
from acsflow.blocks._core import DOC_SECTIONS
from acsflow.blocks.environment import Disturbance, FaultSchedule, SetpointSchedule
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError

SIGMA = 5.68e-5


@pytest.mark.parametrize("blk", environment.BLOCKS, ids=lambda b: b.__name__)
def test_docstring_sections(blk):
    for section in DOC_SECTIONS:
        assert f"\n    {section}\n    {'-' * len(section)}\n" in blk.__doc__, section
    assert f"type: {blk.__name__}" in blk.__doc__


@pytest.mark.parametrize("blk", environment.BLOCKS, ids=lambda b: b.__name__)
def test_declared_feedthrough_matches_measured(blk):
    h = BlockHarness(blk)
    assert h.feedthrough(t=30.0) == h.declared_feedthrough()
    assert all(v == set() for v in h.declared_feedthrough().values())


@pytest.mark.parametrize(
    "blk, bad",
    [
        (Disturbance, {"sample_s": 0.0}),
        (Disturbance, {"sigma": -1e-5}),
        (Disturbance, {"sigma": [1e-5, -1e-5]}),
        (Disturbance, {"sigma": [1e-5, 1e-5, 1e-5], "bias": [1e-5, 0.0]}),
        (Disturbance, {"sigma": 1e-5, "amplitude": [1e-5, 0.0, 0.0]}),
        (Disturbance, {"orbit_period_s": 0.0}),
        (SetpointSchedule, {"times_min": [0.0, float("nan")]}),
        (FaultSchedule, {"v_bus_nominal": -8.0}),
        (FaultSchedule, {"i_max_nominal": -1.0}),
        (FaultSchedule, {"vbus_faults": [10.0, 20.0]}),
        (FaultSchedule, {"current_faults": [[10.0, 20.0, 0.3], [1.0, 2.0]]}),
        (FaultSchedule, {"vbus_fault": []}),
    ],
)
def test_bad_params_rejected(blk, bad):
    with pytest.raises(ParamError):
        BlockHarness(blk, **bad)


# ----------------------------------------------------------------- Disturbance
def test_disturbance_update_and_hold():
    h = BlockHarness(Disturbance)
    assert h.values[0]["sigma"] == SIGMA and h.values[0]["sample_s"] == 0.1
    np.testing.assert_array_equal(h.initial_state(), [0.0])
    nxt = h.update(x=[0.0], w=[2.0])
    assert nxt[0] == pytest.approx(2.0 * SIGMA)
    assert h.outputs(x=nxt)["disturbance"] == pytest.approx(2.0 * SIGMA)
    assert np.shape(h.outputs(x=nxt)["disturbance"]) == ()
    # held between samples: the output changes only every sample_s = 10 base steps
    sim = h.simulate(2.0, dt=0.01, seed=3)
    d = sim["disturbance"]
    assert np.all(d[:10] == 0.0)
    changes = np.flatnonzero(np.diff(d)) + 1
    assert set(changes) <= set(range(10, 201, 10)) and len(changes) >= 18


def test_disturbance_bias_is_added_to_every_sample():
    h = BlockHarness(Disturbance, bias=2e-5, sigma=[1e-5, 3e-5])
    nxt = h.update(x=[0.0, 0.0], w=[1.0, -2.0])
    np.testing.assert_allclose(nxt, [2e-5 + 1e-5, 2e-5 - 6e-5], rtol=0, atol=1e-20)
    sim = BlockHarness(Disturbance, bias=-4e-5).simulate(500.0, dt=0.1, seed=2)
    d = sim["disturbance"][1:]
    assert abs(np.mean(d) + 4e-5) < 4 * SIGMA / math.sqrt(len(d))


def test_disturbance_orbital_sinusoid_and_bias_per_axis():
    """d = bias + A sin(2π t/T_orb + φ) + σ w, sampled at each update time, per axis."""
    bias, amp, phase = [1e-5, -2e-5, 0.0], [3e-5, 0.0, 1e-5], [0.0, 0.5, -1.0]
    h = BlockHarness(Disturbance, sigma=[0.0, 0.0, 0.0], bias=bias, amplitude=amp, phase=phase,
                     sample_s=6.0)
    sim = h.simulate(12000.0, dt=6.0)
    t = sim["time"][:-1]
    want = (np.array(bias) + np.array(amp) * np.sin(2 * np.pi * t[:, None] / 5700.0
                                                    + np.array(phase)))
    np.testing.assert_allclose(sim["disturbance"][1:], want, rtol=1e-12, atol=1e-20)
    # over whole orbits the sinusoid averages out, leaving the bias
    whole = int(round(5700.0 / 6.0))
    np.testing.assert_allclose(sim["disturbance"][1:whole + 1].mean(axis=0), bias, atol=1e-9)
    # a single number for every axis, with Gaussian noise on top
    h1 = BlockHarness(Disturbance, sigma=[SIGMA, SIGMA], bias=2e-5, amplitude=1e-5)
    nxt = h1.update(t=1425.0, x=[0.0, 0.0], w=[1.0, -1.0])
    np.testing.assert_allclose(nxt, [2e-5 + 1e-5 + SIGMA, 2e-5 + 1e-5 - SIGMA], rtol=1e-12)
    check_batched(Disturbance, [
        dict(params={"sigma": [SIGMA] * 3, "bias": bias, "amplitude": 0.0}, x=[0.0] * 3,
             inputs={}, w=[1.0] * 3),
        dict(params={"sigma": [SIGMA] * 3, "bias": [0.0] * 3, "amplitude": 1e-5}, x=[0.0] * 3,
             inputs={}, w=[0.5, 0.2, 0.1]),
        dict(params={"sigma": [0.0] * 3, "bias": bias, "amplitude": 2e-5, "phase": 1.0},
             x=[0.0] * 3, inputs={}, w=[0.0] * 3),
    ], t=700.0)
    check_numba_scalar(Disturbance, {"sigma": [SIGMA] * 3, "bias": 1e-5, "amplitude": amp},
                       x=[0.0] * 3, t=700.0)


def test_disturbance_statistics():
    h = BlockHarness(Disturbance)
    sim = h.simulate(2000.0, dt=0.1, seed=7)  # one draw per step
    d = sim["disturbance"][1:]  # the first output is the initial hold (0)
    assert len(d) == 20000
    assert np.std(d) == pytest.approx(SIGMA, rel=0.03)
    assert abs(np.mean(d)) < 4 * SIGMA / math.sqrt(len(d))
    # independent draws: lag-1 autocorrelation near zero
    assert abs(np.corrcoef(d[:-1], d[1:])[0, 1]) < 0.05


def test_disturbance_reproducible_per_seed():
    h = BlockHarness(Disturbance)
    a = h.simulate(5.0, dt=0.1, seed=1)["disturbance"]
    b = h.simulate(5.0, dt=0.1, seed=1)["disturbance"]
    c = h.simulate(5.0, dt=0.1, seed=2)["disturbance"]
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    hb = BlockHarness(Disturbance, scenarios=[{}, {}])
    both = hb.simulate(5.0, dt=0.1, seed=1)["disturbance"]
    np.testing.assert_array_equal(both[:, 0], a)
    assert not np.array_equal(both[:, 0], both[:, 1])


def test_disturbance_array_sigma():
    sig = [1e-5, 2e-5, 3e-5]
    h = BlockHarness(Disturbance, sigma=sig, sample_s=0.5)
    assert Disturbance.noise_size(h.values[0]) == 3
    assert Disturbance.state_size(h.values[0]) == 3
    assert Disturbance.period_s(h.values[0]) == 0.5
    np.testing.assert_allclose(h.update(x=[0, 0, 0], w=[1.0, -1.0, 2.0]), [1e-5, -2e-5, 6e-5])
    sim = h.simulate(5000.0, dt=0.5, seed=0)
    d = sim["disturbance"][1:]
    assert d.shape == (10000, 3)
    np.testing.assert_allclose(np.std(d, axis=0), sig, rtol=0.04)


# ----------------------------------------------------------------- SetpointSchedule
def test_setpoint_piecewise():
    h = BlockHarness(SetpointSchedule, times_min=[0.0, 10.0, 20.0], angles_deg=[5.0, -5.0, 2.5],
                     initial_deg=1.0)
    deg = math.pi / 180
    for t, angle in [(0.0, 5.0), (599.9, 5.0), (600.0, -5.0), (1199.0, -5.0), (1200.0, 2.5),
                     (1e6, 2.5)]:
        assert h.outputs(t=t)["angle"] == pytest.approx(angle * deg, rel=1e-15), t
    late = BlockHarness(SetpointSchedule, times_min=[5.0], angles_deg=[7.0], initial_deg=-2.0)
    assert late.outputs(t=299.0)["angle"] == pytest.approx(-2.0 * deg)
    assert late.outputs(t=300.0)["angle"] == pytest.approx(7.0 * deg)
    assert BlockHarness(SetpointSchedule).outputs(t=100.0)["angle"] == 0.0


def test_setpoint_last_entry_wins():
    h = BlockHarness(SetpointSchedule, times_min=[0.0, 10.0, 5.0], angles_deg=[1.0, 2.0, 3.0])
    assert h.outputs(t=400.0)["angle"] == pytest.approx(3.0 * math.pi / 180)
    assert h.outputs(t=700.0)["angle"] == pytest.approx(3.0 * math.pi / 180)


# ----------------------------------------------------------------- FaultSchedule
def test_fault_schedule_nominal_and_windows():
    h = BlockHarness(FaultSchedule)
    assert h.outputs(t=1e5) == {"v_bus": 8.0, "i_max": 1.0}
    h = BlockHarness(FaultSchedule, vbus_faults=[[10.0, 20.0, 2.0]],
                     current_faults=[15.0, 30.0, 0.3])
    for t_min, v, i in [(0.0, 8.0, 1.0), (9.99, 8.0, 1.0), (10.0, 2.0, 1.0), (15.0, 2.0, 0.3),
                        (19.99, 2.0, 0.3), (20.0, 8.0, 0.3), (30.0, 8.0, 1.0)]:
        out = h.outputs(t=t_min * 60.0)
        assert (out["v_bus"], out["i_max"]) == (v, i), t_min


def test_fault_schedule_overlap_takes_minimum():
    rows = [[10.0, 40.0, 5.0], [20.0, 30.0, 0.5], [25.0, 50.0, 3.0]]
    h = BlockHarness(FaultSchedule, vbus_faults=rows, current_faults=[[0, 100, 0.6],
                                                                      [50, 60, 0.4]])
    for t_min, v in [(5, 8.0), (15, 5.0), (22, 0.5), (27, 0.5), (35, 3.0), (45, 3.0), (55, 8.0)]:
        assert h.outputs(t=t_min * 60.0)["v_bus"] == v, t_min
    assert h.outputs(t=55 * 60.0)["i_max"] == 0.4
    assert h.outputs(t=65 * 60.0)["i_max"] == 0.6
    # flat and nested rows are the same schedule
    flat = BlockHarness(FaultSchedule, vbus_faults=[x for r in rows for x in r])
    for t_min in (5, 15, 22, 35, 55):
        assert flat.outputs(t=t_min * 60.0)["v_bus"] == h.outputs(t=t_min * 60.0)["v_bus"]


def test_fault_schedule_batched():
    hb = BlockHarness(FaultSchedule, scenarios=[{"vbus_faults": [[1, 2, 3.0]]},
                                                {"vbus_faults": [[0, 5, 0.5]]}])
    np.testing.assert_array_equal(hb.outputs(t=90.0)["v_bus"], [3.0, 0.5])
    np.testing.assert_array_equal(hb.outputs(t=200.0)["v_bus"], [8.0, 0.5])


def test_kernels_compile_with_numba(numba_ops):
    check_numba_scalar(Disturbance, x=[1e-5])
    check_numba_scalar(Disturbance, {"sigma": [1e-5, 2e-5, 3e-5]}, x=[1e-5, 0.0, 2e-5])
    check_numba_scalar(SetpointSchedule, {"times_min": [0.0, 1.0], "angles_deg": [2.0, 3.0]},
                       t=70.0)
    check_numba_scalar(SetpointSchedule)
    check_numba_scalar(FaultSchedule, {"vbus_faults": [[0.0, 2.0, 3.0], [1.0, 5.0, 2.0]],
                                       "current_faults": [0.5, 3.0, 0.3]}, t=70.0)
    check_numba_scalar(FaultSchedule)


def test_vectorized_flags():
    """The schedules loop over their entries, so they run one scenario at a time."""
    assert Disturbance.vectorized
    assert not SetpointSchedule.vectorized and not FaultSchedule.vectorized


def test_batched_equals_per_scenario():
    check_batched(Disturbance, [
        dict(params={}, x=[1e-5], inputs={}, w=[2.0]),
        dict(params={"sigma": 1e-4}, x=[0.0], inputs={}, w=[-1.0]),
        dict(params={"sigma": 0.0, "sample_s": 0.5}, x=[3e-5], inputs={}, w=[0.5]),
    ])
    check_batched(Disturbance, [
        dict(params={"sigma": [1e-5, 2e-5, 3e-5]}, x=[1e-5, 0.0, 2e-5], inputs={},
             w=[1.0, -1.0, 2.0]),
        dict(params={"sigma": [3e-5, 0.0, 1e-5]}, x=[0.0, 4e-5, 0.0], inputs={},
             w=[0.1, 0.2, 0.3]),
        dict(params={"sigma": [1e-6, 1e-6, 1e-6]}, x=None, inputs={}, w=[-3.0, 0.0, 3.0]),
    ])
    # a 2-D sigma: the output keeps sigma's shape (2, 2), the state is its 4 elements
    check_batched(Disturbance, [
        dict(params={"sigma": [[1.0, 2.0], [3.0, 4.0]]}, x=[1.0, 2.0, 3.0, 4.0], inputs={},
             w=[1.0, 1.0, -1.0, 0.5]),
        dict(params={"sigma": [[0.0, 1.0], [1.0, 0.0]]}, x=[5.0, 6.0, 7.0, 8.0], inputs={},
             w=[2.0, 2.0, 2.0, 2.0]),
        dict(params={"sigma": [[1.0, 1.0], [2.0, 2.0]]}, x=None, inputs={}, w=[0.0, 1.0, 2.0, 3.0]),
    ])
    # same schedule lengths across the batch (a batched array parameter has one shape)
    for t in (0.0, 70.0, 400.0, 1e4):
        check_batched(SetpointSchedule, [
            dict(params={"times_min": [0.0, 1.0], "angles_deg": [2.0, 3.0]}, inputs={}),
            dict(params={"times_min": [5.0, 6.0], "angles_deg": [-1.0, 4.0],
                         "initial_deg": 0.5}, inputs={}),
            dict(params={"times_min": [1.0, 0.5], "angles_deg": [7.0, -7.0],
                         "initial_deg": -3.0}, inputs={}),
        ], t=t)
        check_batched(FaultSchedule, [
            dict(params={"vbus_faults": [[0.0, 2.0, 3.0], [1.0, 5.0, 2.0]],
                         "current_faults": [[0.5, 3.0, 0.3]]}, inputs={}),
            dict(params={"vbus_faults": [[2.0, 8.0, 0.5], [3.0, 4.0, 5.0]],
                         "current_faults": [[0.0, 100.0, 0.6]], "v_bus_nominal": 7.0},
                 inputs={}),
            dict(params={"vbus_faults": [[10.0, 20.0, 1.0], [0.0, 0.5, 6.0]],
                         "current_faults": [[1.0, 2.0, 0.0]], "i_max_nominal": 0.8},
                 inputs={}),
        ], t=t)
