"""The envelope studies end to end (slow: simulations, cached in out/data): the committed
physics models are what the design recipe gives, and unseen fault-free envelope runs raise
no flag with either decision while a large fault is declared within 3 min."""

import os

import numpy as np
import pytest

from acsflow.fdi.decision.thresholds import Thresholds
from acsflow.fdi.observers import physics
from acsflow.fdi.observers.detectors import SPEC, Chain
from acsflow.fdi.scenarios import envelope
from acsflow.fdi.studies import envelope_detectors, envelope_runs, physics_detector
from acsflow.runtime.manifest import REPO

pytestmark = pytest.mark.slow


def test_committed_models_are_the_design_recipes():
    """models/physics*.npz regenerate from the design runs (seed 1), and the diagrams' h
    is at least the design's (2 x the largest fault-free statistic)."""
    sc, sw = physics_detector.design_runs()
    c_tau, c_u = physics_detector.fit_correction(sc, sw)
    committed = physics.read_model(os.path.join(REPO, "models", "physics.npz"))
    np.testing.assert_allclose(c_tau, committed["c_tau"], rtol=1e-6)
    np.testing.assert_allclose(c_u, committed["c_u"], rtol=1e-6)
    r = physics_detector.residual(sc, sw, committed)
    sp = sw["setpoint.angle"]
    rule = Thresholds.load(os.path.join(REPO, "models", "physics_thresholds.npz"))
    np.testing.assert_allclose(physics_detector.rule_thresholds(r, sp).upper, rule.upper)
    cus = Thresholds.load(os.path.join(REPO, "models", "physics_cusum_thresholds.npz"))
    np.testing.assert_allclose(physics_detector.cusum_thresholds(r, sp).lower, cus.lower)
    assert envelope_detectors.CUSUM_PARAMS["h"] >= physics_detector.design_h(r, sp, cus)


def test_unseen_fault_free_runs_and_a_large_fault():
    """Six unseen scenarios (seed 9, 600 min; never used elsewhere): no flag from the
    20-min rule or the CUSUM; the same six with 8 -> 2 V at 300 min: the CUSUM declares
    within 3 min of the fault acting on every one."""
    env = envelope.load()
    fault_free = envelope.sample(env, 6, seed=9)
    sc = [envelope_runs.with_fault(s, None) for s in fault_free] + [
        envelope_runs.with_fault(s, "vbus", 2.0, 300.0) for s in fault_free]
    sw = envelope_runs.simulate(sc, 600.0, label="envelope_test_s9",
                                 signals=envelope_runs.FAULT_SIGNALS)
    chain = Chain(SPEC["physics"])
    rule = envelope_detectors.decide(chain, "rule", sc, sw)
    cusum = envelope_detectors.decide(chain, "cusum", sc, sw)
    assert not rule[:6].any() and not cusum[:6].any()
    onset = np.full(12, 300.0)
    acts = envelope_detectors.acting(sw, onset)
    first_act = sw.time_min[np.argmax(acts, 1)]
    s = envelope_detectors.score(cusum, sw.time_min, first_act)
    assert not s.false_before[6:].any()
    assert np.all(acts[6:].any(1)) and np.all(s.delay_min[6:] <= 3.0), s.delay_min[6:]
