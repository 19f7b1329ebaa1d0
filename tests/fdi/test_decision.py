"""The offline decision chain equals the diagram blocks sample by sample."""

import numpy as np
import pytest

from acsflow.blocks.detection import MovingAverage, PersistenceDecision, ThresholdComparator
from acsflow.fdi.decision import decide, minutes_since_change, moving_average
from acsflow.runtime.harness import BlockHarness


def step_block(h, inputs_per_sample, sample_s):
    x = h.initial_state()
    outs = []
    for k, inputs in enumerate(inputs_per_sample):
        t = k * sample_s
        outs.append(h.outputs(t, x, **inputs))
        x = h.update(t, x, **inputs)
    return outs


def test_moving_average_matches_block():
    r = np.random.default_rng(0).standard_normal(60)
    h = BlockHarness(MovingAverage, window=9)
    block = [o["y"] for o in step_block(h, [{"u": v} for v in r], 6.0)]
    np.testing.assert_allclose(moving_average(r[None], 9)[0], block, rtol=0, atol=1e-12)


def test_minutes_since_change():
    sp = np.array([[0, 0, 1, 1, 1, 2, 2]], float)
    np.testing.assert_allclose(minutes_since_change(sp, 6.0)[0],
                               [0, 0.1, 0, 0.1, 0.2, 0, 0.1])


def test_decision_matches_blocks_on_a_random_record():
    rng = np.random.default_rng(5)
    n, sample_s = 400, 6.0
    setpoint = np.repeat([0.0, 0.05, 0.1], [100, 150, 150])
    residual = np.cumsum(rng.standard_normal(n)) * 0.05
    curve = dict(times_min=[0.0, 5.0, 30.0], upper=[2.0, 0.6, 0.4], lower=[-2.0, -0.6, -0.4])
    comparator = BlockHarness(ThresholdComparator, **curve)
    persistence = BlockHarness(PersistenceDecision, persist_min=2.0)
    band = step_block(comparator, [{"residual": r, "setpoint": s}
                                   for r, s in zip(residual, setpoint, strict=True)], sample_s)
    decision = step_block(persistence, [{"outside": o["outside"]} for o in band], sample_s)
    got = decide(residual[None], minutes_since_change(setpoint[None], sample_s),
                 sample_s=sample_s, persist_min=2.0, **curve)
    np.testing.assert_array_equal(got.outside[0], [o["outside"] == 1.0 for o in band])
    np.testing.assert_array_equal(got.flag[0], [o["flag"] == 1.0 for o in decision])
    np.testing.assert_allclose(got.onset_min[0], [o["onset_min"] for o in decision])
    assert got.flag.any() and not got.flag.all()  # the record exercises both outcomes


def test_a_confirmed_decision_needs_both_bands_left_for_the_persistence_time():
    from acsflow.fdi.decision import both, decide_band

    # 40 samples of 6 s (4 min), two residuals outside their +-0.5 bands where they are 1
    a = np.zeros((1, 40))
    b = np.zeros((1, 40))
    a[0, 5:35] = 1.0  # outside from 0.5 to 3.4 min
    b[0, 10:40] = 1.0  # outside from 1.0 min on
    b[0, 20] = 0.0  # back inside once, at 2.0 min
    da, db = (decide_band(r, np.full_like(r, 0.5), np.full_like(r, -0.5), 6.0, 1.0) for r in (a, b))
    d = both(da, db, persist_min=1.0)
    np.testing.assert_array_equal(d.outside[0], (a[0] > 0.5) & (b[0] > 0.5))
    # both outside 1.0-1.9 min (0.9 min: never flagged) and 2.1-3.4 min: flagged from 3.1
    assert np.flatnonzero(d.flag[0]).tolist() == list(range(31, 35))
    assert d.onset_min[0, 31] == pytest.approx(2.1)
    assert da.flag[0].any() and db.flag[0].any()  # each alone would flag earlier
