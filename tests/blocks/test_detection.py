"""MovingAverage, ThresholdComparator and PersistenceDecision against hand-computed values."""

import numpy as np
import pytest

from acsflow.blocks.detection import (
    NEVER,
    MovingAverage,
    PersistenceDecision,
    ThresholdComparator,
)
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError


def run_discrete(h, inputs_per_step, period):
    """Step a discrete block by hand: output then update at each sample."""
    x = h.initial_state()
    outs = []
    for k, inputs in enumerate(inputs_per_step):
        t = k * period
        outs.append(h.outputs(t, x, **inputs))
        x = h.update(t, x, **inputs)
    return outs


def test_moving_average_matches_numpy_window_mean():
    rng = np.random.default_rng(3)
    u = rng.standard_normal(40)
    h = BlockHarness(MovingAverage, window=7, period_s=6.0)
    got = [o["y"] for o in run_discrete(h, [{"u": v} for v in u], 6.0)]
    want = [u[max(0, k - 6): k + 1].mean() for k in range(len(u))]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-14)


def test_moving_average_window_one_is_identity_and_window_validated():
    h = BlockHarness(MovingAverage, window=1)
    got = [o["y"] for o in run_discrete(h, [{"u": v} for v in (3.0, -1.0, 2.5)], 6.0)]
    assert got == [3.0, -1.0, 2.5]
    with pytest.raises(ParamError):
        BlockHarness(MovingAverage, window=0)
    with pytest.raises(ParamError):
        BlockHarness(MovingAverage, window=2.5)


def test_moving_average_feedthrough():
    h = BlockHarness(MovingAverage, window=3)
    assert h.feedthrough(u=1.0) == h.declared_feedthrough() == {"y": {"u"}}


CURVE = {"times_min": [0.0, 10.0, 20.0], "upper": [3.0, 1.0, 1.0], "lower": [-3.0, -1.0, -1.0]}


def test_threshold_curve_follows_time_since_setpoint_change():
    h = BlockHarness(ThresholdComparator, **CURVE, period_s=60.0)
    # setpoint changes at minute 5; thresholds restart from the curve's start there
    steps = [{"residual": 0.0, "setpoint": 0.0 if k < 5 else 0.1} for k in range(12)]
    outs = run_discrete(h, steps, 60.0)
    uppers = [o["upper"] for o in outs]
    assert uppers[:5] == pytest.approx([3.0, 2.8, 2.6, 2.4, 2.2])
    assert uppers[5:] == pytest.approx([3.0, 2.8, 2.6, 2.4, 2.2, 2.0, 1.8])
    assert [o["lower"] for o in outs][5] == pytest.approx(-3.0)


def test_threshold_comparator_flags_both_sides():
    h = BlockHarness(ThresholdComparator, **CURVE)
    assert h.outputs(0.0, None, residual=3.5, setpoint=0.0)["outside"] == 1.0
    assert h.outputs(0.0, None, residual=-3.5, setpoint=0.0)["outside"] == 1.0
    assert h.outputs(0.0, None, residual=2.9, setpoint=0.0)["outside"] == 0.0


def test_threshold_curves_validated():
    with pytest.raises(ParamError, match="same length"):
        BlockHarness(ThresholdComparator, times_min=[0, 1], upper=[1.0], lower=[-1.0, -1.0])
    with pytest.raises(ParamError, match="increasing"):
        BlockHarness(ThresholdComparator, times_min=[1, 0], upper=[1, 1], lower=[-1, -1])
    with pytest.raises(ParamError, match="exceed"):
        BlockHarness(ThresholdComparator, times_min=[0], upper=[-1.0], lower=[1.0])


def test_threshold_feedthrough():
    h = BlockHarness(ThresholdComparator, **CURVE)
    measured = h.feedthrough(1.0, None, residual=2.9, setpoint=0.0)
    assert measured["outside"] == {"residual"}
    declared = h.declared_feedthrough()
    assert all(measured[k] <= declared[k] for k in declared)
    # the setpoint moves the thresholds after time has passed since the last change
    x = np.array([0.0, 0.0])
    moved = h.feedthrough(300.0, x, residual=0.0, setpoint=0.0)
    assert moved["upper"] == {"setpoint"}


QUIET = {"residual": 0.0, "upper": 1e-4, "lower": -1e-4}
"""PersistenceDecision's band inputs with the residual at the band's centre (no deficit)."""


def test_persistence_declares_after_exactly_twenty_minutes():
    h = BlockHarness(PersistenceDecision, persist_min=20.0, period_s=6.0)
    outside = [0.0] * 10 + [1.0] * 205
    outs = run_discrete(h, [{"outside": v, **QUIET} for v in outside], 6.0)
    flags = np.array([o["flag"] for o in outs])
    first = int(np.argmax(flags))
    assert (first - 10) * 6.0 == pytest.approx(1200.0)  # declared 20 min after the crossing
    assert outs[first]["onset_min"] == pytest.approx(10 * 6.0 / 60.0)
    assert flags[first:].all() and not flags[:first].any()


def test_persistence_resets_on_a_short_excursion_and_is_not_latched():
    h = BlockHarness(PersistenceDecision, persist_min=1.0, period_s=6.0)
    pattern = [1.0] * 5 + [0.0] + [1.0] * 11 + [0.0] * 2
    flags = [o["flag"] for o in run_discrete(h, [{"outside": v, **QUIET} for v in pattern], 6.0)]
    assert flags[:16] == [0.0] * 16          # 5 samples then a break: no flag
    assert flags[16] == 1.0                  # 10 samples after the restart = 60 s
    assert flags[17:] == [0.0, 0.0]          # back inside: flag drops
    onset = run_discrete(h, [{"outside": 0.0, **QUIET}], 6.0)[0]["onset_min"]
    assert onset == -1.0


def test_persistence_feedthrough():
    h = BlockHarness(PersistenceDecision)
    measured = h.feedthrough(1200.0, np.array([0.0, 0.0]), outside=1.0, **QUIET)
    declared = h.declared_feedthrough()
    assert measured["flag"] == declared["flag"] == {"outside"}
    assert measured["onset_min"] == declared["onset_min"] == {"outside"}
    assert measured["severity"] <= declared["severity"]


# ----- one scenario compiled, a batch vectorised or scenario by scenario -----


def test_vectorised_flags():
    assert not MovingAverage.vectorized and not ThresholdComparator.vectorized
    assert PersistenceDecision.vectorized
    assert MovingAverage.compiled and ThresholdComparator.compiled and PersistenceDecision.compiled


@pytest.mark.parametrize(
    "x", [None, [1.0, 2.0, 0.0, 2.0, 2.0], [1.0, 2.0, 3.0, 3.0, 1.0]],
    ids=["empty", "filling", "full"],
)
def test_moving_average_compiles_with_numba(x, check_numba):
    check_numba(MovingAverage, {"window": 3}, {"u": 0.5}, x=x)


@pytest.mark.parametrize(
    ("t", "x", "inputs"),
    [(0.0, [0.0, 0.0], {"residual": 3.5, "setpoint": 0.0}),
     (300.0, [0.0, 0.0], {"residual": 2.9, "setpoint": 0.0}),
     (300.0, [60.0, 0.0], {"residual": -1.5, "setpoint": 0.1}),  # a setpoint change
     (9000.0, [60.0, 0.1], {"residual": 1.5, "setpoint": 0.1})],  # past the last point
)
def test_threshold_comparator_compiles_with_numba(t, x, inputs, check_numba):
    check_numba(ThresholdComparator, CURVE, inputs, x=x, t=t)


@pytest.mark.parametrize(
    ("t", "x", "outside"),
    [(0.0, [NEVER, 0.0], 0.0), (60.0, [NEVER, 0.0], 1.0), (1200.0, [0.0, 0.0], 1.0),
     (1200.0, [30.0, 0.0], 1.0), (1200.0, [0.0, 2.0], 1.0), (1200.0, [0.0, 0.0], 0.0)],
)
def test_persistence_compiles_with_numba(t, x, outside, check_numba):
    check_numba(PersistenceDecision, {"persist_min": 20.0},
                {"outside": outside, "residual": 4e-3, "upper": 1e-4, "lower": -1e-4}, x=x, t=t)


def test_batch_equals_three_scenarios(check_batch):
    check_batch(MovingAverage, [{"window": 3, "period_s": 6.0}, {"window": 3, "period_s": 1.0},
                                {"window": 3, "period_s": 60.0}],
                [{"u": 0.5}, {"u": -1.0}, {"u": 2.0}],
                x=[[1.0, 2.0, 0.0, 2.0, 2.0], [1.0, 2.0, 3.0, 3.0, 1.0], [0.0, 0.0, 0.0, 0.0, 0.0]])
    curves = [CURVE, dict(CURVE, upper=[2.0, 2.0, 0.5]), dict(CURVE, times_min=[0.0, 1.0, 2.0])]
    for t in (0.0, 300.0):
        check_batch(ThresholdComparator, curves,
                    [{"residual": 2.9, "setpoint": 0.0}, {"residual": 1.9, "setpoint": 0.1},
                     {"residual": -1.5, "setpoint": 0.0}],
                    x=[[0.0, 0.0], [60.0, 0.0], [120.0, 0.0]], t=t)
    check_batch(PersistenceDecision, [{"persist_min": 20.0}, {"persist_min": 1.0},
                                      {"persist_min": 5.0}],
                [{"outside": 1.0, **QUIET}, {"outside": 1.0, "residual": 7e-3, "upper": 1e-4,
                                               "lower": -1e-4}, {"outside": 0.0, **QUIET}],
                x=[[0.0, 0.0], [NEVER, 0.0], [30.0, 1.0]], t=1200.0)


def test_batched_runs_equal_three_single_runs():
    rng = np.random.default_rng(7)
    n = 60
    cases = [
        (MovingAverage, [{"window": 5, "period_s": s} for s in (6.0, 6.0, 6.0)],
         [{"u": v} for v in rng.standard_normal((n, 3))]),
        (ThresholdComparator, [CURVE, dict(CURVE, lower=[-2.0, -2.0, -0.5]),
                               dict(CURVE, times_min=[0.0, 2.0, 4.0])],
         [{"residual": r, "setpoint": s} for r, s in
          zip(rng.uniform(-3, 3, (n, 3)), np.repeat(rng.integers(0, 3, (n // 10, 3)), 10, 0),
              strict=True)]),
        (PersistenceDecision, [{"persist_min": m} for m in (0.5, 1.0, 2.0)],
         [{"outside": v, "residual": r, "upper": np.full(3, 1e-4), "lower": np.full(3, -1e-4)}
          for v, r in zip((rng.uniform(size=(n, 3)) < 0.8).astype(float),
                          rng.uniform(-1e-2, 1e-2, (n, 3)), strict=True)]),
    ]
    for block, scen, steps in cases:
        hb = BlockHarness(block, scenarios=scen)
        batched = run_discrete(hb, steps, 6.0)
        for b, s in enumerate(scen):
            alone = run_discrete(BlockHarness(block, **s),
                                 [{k: v[b] for k, v in st.items()} for st in steps], 6.0)
            for k in alone[0]:
                np.testing.assert_array_equal([o[k][b] for o in batched], [o[k] for o in alone])


def test_severity_is_the_class_of_the_torque_deficit_at_the_declaration():
    # band [-1e-4, 3e-4] (centre 1e-4); deficit d = |r - 1e-4|: classes at 2e-3 and 6e-3 N*m
    h = BlockHarness(PersistenceDecision, persist_min=1.0, medium_at=2e-3, large_at=6e-3)
    band = {"upper": 3e-4, "lower": -1e-4}
    rs = [0.0] * 3 + [1e-4 + 3e-3] * 11 + [1e-4 + 9e-3] * 4 + [0.0] * 2
    outs = run_discrete(h, [{"outside": float(r != 0.0), "residual": r, **band} for r in rs], 6.0)
    sev = [o["severity"] for o in outs]
    # declared at sample 3 + 10 (1 min after leaving the band) with d = 3e-3: medium, held
    # while the flag is up though the deficit then grows to 9e-3; 0 once it drops
    assert sev == [0.0] * 13 + [2.0] * 5 + [0.0] * 2
    assert [o["flag"] for o in outs] == [0.0] * 13 + [1.0] * 5 + [0.0] * 2
    # a declaration at the larger deficit is large; the baseline's volts scale by k_t*G_d
    late = run_discrete(h, [{"outside": 1.0, "residual": 1e-4 + 9e-3, **band}] * 11, 6.0)
    assert late[-1]["severity"] == 3.0
    volts = BlockHarness(PersistenceDecision, persist_min=0.1, scale=5.51e-3)
    one = run_discrete(volts, [{"outside": 1.0, "residual": 0.5, "upper": 0.01,
                                "lower": -0.01}] * 2, 6.0)  # 0.5 V -> 2.76e-3 N*m
    assert [o["severity"] for o in one] == [0.0, 2.0]


def test_severity_bounds_are_checked():
    with pytest.raises(ParamError, match="large_at must exceed medium_at"):
        BlockHarness(PersistenceDecision, medium_at=5e-3, large_at=2e-3)
