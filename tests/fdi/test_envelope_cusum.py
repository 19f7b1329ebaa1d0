"""The CUSUM decision of the physics detector: delay bounds on a residual step (decision_cusum.yaml
replayed on it), against its closed form, the committed diagrams' parameters, and the
detector in the loop."""

import os

import numpy as np
import pytest
import yaml

from acsflow.fdi.decision.thresholds import Thresholds
from acsflow.fdi.studies import envelope_detectors, physics_detector
from acsflow.runtime.manifest import REPO

CURVES = Thresholds.load(os.path.join(REPO, "models", "physics_cusum_thresholds.npz"))
K, H = envelope_detectors.CUSUM_PARAMS["k"], envelope_detectors.CUSUM_PARAMS["h"]
N = 1500  # 6-s samples: 150 min
ONSET = 600  # sample of the fault (60 min)
SIZES = {"8->3 V": 6.55e-3, "8->4 V": 5e-4}
"""Residual shifts, N*m: k_t times the current the EMF block cuts at 25 rad/s, 23 degC
(G_d·K_f·|V_h|: 226 mA at 3 V, ~17 mA at 4 V; reaction_wheel.md 1.4)."""


def _record(shift, seed=0):
    """A setpoint step at t = 0, fault-free noise (the 31-s torque-noise sine averaged over
    6 s, 1.45e-5 N*m, plus white 1e-5 N*m), a residual step of ``shift`` at ONSET."""
    t = np.arange(1, N + 1) * 6.0
    r = 1.45e-5 * np.sin(0.2 * t) + np.random.default_rng(seed).normal(0, 1e-5, N)
    r[ONSET:] += shift
    setpoint = np.full(N, 0.05)
    return r[None], setpoint[None]


def _first_flag(shift, seed=0):
    r, sp = _record(shift, seed)
    flag = physics_detector.cusum_outputs(r, sp, CURVES, K, H)["flag"]
    hits = np.flatnonzero(flag[0] > 0.5)
    return hits[0] if hits.size else None


def test_no_flag_without_a_fault():
    for seed in range(5):
        assert _first_flag(0.0, seed) is None


@pytest.mark.parametrize("name", sorted(SIZES))
def test_delay_within_the_closed_form_bound(name):
    """After the 1-min moving average fills (window samples) the statistic grows by at
    least z − k per sample (z = shift / steady half-width): delay <= window + ceil(h/(z−k))."""
    shift = SIZES[name]
    half = 0.5 * (CURVES.upper[-1] - CURVES.lower[-1])
    z = shift / half
    bound = CURVES.window + int(np.ceil(H / (0.9 * (z - K))))  # 10 % for the noise
    first = _first_flag(shift)
    assert first is not None and first >= ONSET
    assert first - ONSET <= bound, (first - ONSET, bound)


def test_large_fault_within_three_minutes():
    first = _first_flag(SIZES["8->3 V"])
    assert (first - ONSET) * 6.0 / 60.0 <= 3.0


def test_diagrams_carry_the_designed_parameters():
    """decision_cusum.yaml's defaults are detectors/physics_cusum.yaml's, whose k and h the
    studies read (CUSUM_PARAMS)."""
    for rel in ("decision_cusum.yaml", "detectors/physics_cusum.yaml"):
        with open(os.path.join(REPO, "diagrams", "fdi", rel)) as fh:
            par = yaml.safe_load(fh)["parameters"]
        assert (par["k"], par["h"]) == (K, H), rel


@pytest.mark.slow
def test_in_the_loop_large_fault_declared_with_onset_and_severity():
    """diagrams/fdi/envelope_check.yaml (compiled): 8 -> 3 V at 10 min under a sustained
    -1e-4 N*m torque at -40 rad/s: the CUSUM declares within 3 min, estimates the onset
    within 0.5 min and classes its torque deficit (medium or large); the 20-min rule needs
    20 min."""
    import acsflow.api as af

    d = af.load(os.path.join(REPO, "diagrams", "fdi", "envelope_check.yaml")).set(
        vbus_faults=[[10.0, 1e9, 3.0]], omega0=-40.0, disturbance_bias=-1e-4)
    res = d.simulate(duration=40 * 60.0)
    t = res.time / 60.0
    flag = np.ravel(res["cusum.flag"]) > 0.5
    first = t[np.argmax(flag)]
    assert flag.any() and 10.0 <= first <= 13.0
    k = np.argmax(flag)
    assert abs(np.ravel(res["cusum.onset_min"])[k + 5] - 10.0) <= 0.5
    # severity: the class of the torque deficit |shift| x half-width (closed form, the
    # boundaries of diagrams/fdi/decision_cusum.yaml)
    from acsflow.blocks.detection import severity_class

    par = yaml.safe_load(open(os.path.join(REPO, "diagrams", "fdi", "decision_cusum.yaml")))
    half = 0.5 * (np.ravel(res["cusum.upper"]) - np.ravel(res["cusum.lower"]))
    deficit = np.abs(np.ravel(res["cusum/decision/cusum.shift"])) * half
    want = severity_class(deficit[k + 5], par["parameters"]["medium_at"],
                          par["parameters"]["large_at"])
    assert np.ravel(res["cusum.severity"])[k + 5] == want >= 2.0
    rule = np.ravel(res["rule.flag"]) > 0.5
    assert not rule[t < 30.0].any()
