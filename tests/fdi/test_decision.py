"""Threshold design decides logged records with the decision blocks' own functions."""

import numpy as np

from acsflow.blocks.detection import PersistenceDecision, ThresholdComparator, decide_records
from acsflow.fdi.decision.thresholds import Thresholds
from acsflow.runtime.harness import BlockHarness


def step_block(h, inputs_per_sample, sample_s):
    x = h.initial_state()
    outs = []
    for k, inputs in enumerate(inputs_per_sample):
        t = k * sample_s
        outs.append(h.outputs(t, x, **inputs))
        x = h.update(t, x, **inputs)
    return outs


def test_flags_of_logged_records_equal_the_blocks():
    rng = np.random.default_rng(5)
    n, sample_s = 400, 6.0
    setpoint = np.repeat([0.0, 0.05, 0.1], [100, 150, 150])
    filtered = np.cumsum(rng.standard_normal(n)) * 0.05
    th = Thresholds(np.array([0.0, 5.0, 30.0]), np.array([0.0, 0.0, 0.0]),
                    np.array([0.4, 0.12, 0.08]), 5.0, -5.0, 250, sample_s, persist_min=2.0)
    comparator = BlockHarness(ThresholdComparator, times_min=th.times_min.tolist(),
                              upper=th.upper.tolist(), lower=th.lower.tolist())
    persistence = BlockHarness(PersistenceDecision, persist_min=2.0)
    band = step_block(comparator, [{"residual": r, "setpoint": s}
                                   for r, s in zip(filtered, setpoint, strict=True)], sample_s)
    steps = [{"outside": o["outside"], "residual": r, "upper": o["upper"], "lower": o["lower"]}
             for o, r in zip(band, filtered, strict=True)]
    decision = step_block(persistence, steps, sample_s)
    since = np.array([o["since_min"] for o in band])
    time_s = np.arange(n) * sample_s
    got = th.flags(filtered[None], since[None], time_s)[0]
    np.testing.assert_array_equal(got, [o["flag"] for o in decision])
    assert got.any() and not got.all()  # the record exercises both outcomes
    # the comparator's clock: 0 at each setpoint change, +0.1 min per 6-s sample
    np.testing.assert_allclose(since[[0, 1, 100, 101, 250, 399]], [0, 0.1, 0, 0.1, 0, 14.9])


def test_persistence_of_records_needs_the_full_time_outside():
    # 40 samples of 6 s: outside from sample 5 to 34 (3 min), and from 38 on
    outside = np.zeros((1, 40))
    outside[0, 5:35] = 1.0
    outside[0, 38:] = 1.0
    flag = decide_records(outside, np.arange(40) * 6.0, persist_min=2.0)[0]
    # declared 2 min (20 samples) after the excursion began, dropped when it ends
    np.testing.assert_array_equal(np.flatnonzero(flag), np.arange(25, 35))
