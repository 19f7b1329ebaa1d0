"""The Monte Carlo campaign: draws, diagram parameters and scoring on hand-built cases."""

import os

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from acsflow.fdi.decision.views import AxisView
from acsflow.fdi.plant import AXES
from acsflow.fdi.scenarios.campaign import (
    axis_scenario,
    draw_scenarios,
    events_from_decision,
    score,
)
from acsflow.fdi.scenarios.parameters import acs, one_axis
from acsflow.fdi.vocabulary import Conditions, Declaration, Fault, Scenario, magnitude_class

DIAGRAMS = os.path.join(os.path.dirname(__file__), "..", "..", "diagrams")


def scenario(*faults, duration_min=600.0):
    axes = tuple(Conditions(a, setpoint_deg=5.0, omega0=25.0) for a in AXES)
    return Scenario(axes, tuple(faults), 7, duration_min)


def overrides(s, axis=None):
    """The campaign's parameters: acs.yaml, or one axis of fdi/axis.yaml."""
    if axis is None:
        return acs(s, s.duration_min)
    return one_axis(axis_scenario(s, axis), s.duration_min)


def diagram(name):
    with open(os.path.join(DIAGRAMS, name)) as fh:
        return yaml.safe_load(fh)


def test_draws_are_reproducible():
    assert draw_scenarios(30, 4) == draw_scenarios(30, 4)
    assert draw_scenarios(30, 4) != draw_scenarios(30, 5)


def test_draws_mix_healthy_single_double_and_overlapping():
    scs = draw_scenarios(300, 0)
    counts = np.bincount([len(s.faults) for s in scs], minlength=3)
    assert counts.min() > 30 and counts.sum() == 300
    overlapping = [s for s in scs if len(s.faults) == 2
                   and max(f.onset_min for f in s.faults) < min(f.removal_min for f in s.faults)]
    assert overlapping and all(s.faults[0].axis != s.faults[1].axis for s in overlapping)
    classes = {(f.kind, f.magnitude) for s in scs for f in s.faults}
    assert len(classes) == 6


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), duration=st.floats(480.0, 900.0),
       settle=st.floats(0.0, 60.0))
def test_draw_constraints(seed, duration, settle):
    for s in draw_scenarios(8, seed, duration_min=duration, settle_min=settle):
        assert s.duration_min == duration
        assert all(20.0 <= c.omega0 <= 30.0 for c in s.axes)
        assert all(2.5 <= c.setpoint_deg <= 7.5 for c in s.axes)
        for f in s.faults:
            assert settle <= f.onset_min < f.removal_min <= duration - 60.0
            assert 40.0 <= f.removal_min - f.onset_min <= 150.0
        if len(s.faults) == 2:
            a, b = sorted(s.faults, key=lambda f: f.onset_min)
            overlap = b.onset_min < a.removal_min
            assert a.axis != b.axis if overlap else b.onset_min >= a.removal_min + 60.0
        # fault lists as they are, no padding: every fault once, on its own axis
        assert sum(len(v) for k, v in overrides(s).items() if k.endswith("_faults")) == \
            len(s.faults)
        assert sum(len(overrides(s, a)["vbus_faults"]) + len(overrides(s, a)["current_faults"])
                   for a in AXES) == len(s.faults)


def test_draws_need_room_for_two_faults():
    with pytest.raises(ValueError):
        draw_scenarios(1, 0, duration_min=400.0)


def test_magnitude_classes():
    assert [magnitude_class("vbus", v) for v in (5.0, 4.0, 3.0, 2.0, 0.5, 0.0)] == \
        ["small", "small", "medium", "medium", "large", "large"]
    assert [magnitude_class("current", v) for v in (0.6, 0.4, 0.3, 0.1)] == \
        ["small", "small", "medium", "large"]
    with pytest.raises(ValueError):
        _ = Fault("yaw", "vbus", 6.0, 100.0, 200.0).magnitude
    with pytest.raises(ValueError):
        Fault("yaw", "current", 0.3, 200.0, 100.0)


def test_single_axis_overrides_match_fdi_axis_yaml():
    s = scenario(Fault("pitch", "current", 0.3, 100.0, 200.0), Fault("yaw", "vbus", 3.0, 90, 150))
    over = overrides(s, "pitch")
    params = diagram(os.path.join("fdi", "axis.yaml"))["parameters"]
    assert set(over) - {"seed"} <= set(params)
    assert over["current_faults"] == [[100.0, 200.0, 0.3]]
    assert over["vbus_faults"] == []
    assert over["inertia"] == 15.0 and over["kd"] == -900.0
    assert len({overrides(s, a)["seed"] for a in AXES}) == 3


def test_acs_overrides_match_acs_yaml():
    s = scenario(Fault("roll", "vbus", 1.0, 100.0, 200.0))
    over = overrides(s)
    doc = diagram("acs.yaml")
    sub = {k.split(".")[0] for k in over if "." in k}
    assert {k for k in over if "." not in k} - {"seed"} <= set(doc["parameters"])
    assert sub <= set(doc["blocks"])
    assert over["roll_vbus_faults"] == [[100.0, 200.0, 1.0]]
    assert over["yaw_current_faults"] == []
    assert "omega0" in diagram("wheel.yaml")["parameters"]
    assert all(doc["blocks"][f"pid_{a}"]["type"] == "PID" for a in AXES)


def test_acs_overrides_load_as_one_batch():
    from acsflow.fdi.registry import REGISTRY
    from acsflow.runtime.loader import load_diagram

    scs = draw_scenarios(3, 1)
    flat = load_diagram(os.path.join(DIAGRAMS, "acs.yaml"), REGISTRY,
                        [overrides(s) for s in scs], 60.0)
    assert flat.simulation.seeds == tuple(s.seed for s in scs)
    rotor = [p["omega0"] for p in flat.nodes["wheel_yaw/rotor"].params]
    assert rotor == [s.axis("yaw").omega0 for s in scs]


def test_score_hand_built():
    faults = [Fault("roll", "vbus", 4.5, 100.0, 200.0),     # detected, delay 10
              Fault("pitch", "current", 0.1, 100.0, 200.0),  # detected, delay 30
              Fault("yaw", "vbus", 3.0, 100.0, 200.0),       # missed
              Fault("roll", "current", 0.5, 300.0, 400.0)]   # detected, delay 50
    scs = [scenario(*faults[:3]), scenario(faults[3]), scenario(duration_min=600.0)]
    declared = [[("roll", 110.0, 95.0, "small"), ("pitch", 130.0, 100.0, "medium"),
                 ("roll", 150.0, 100.0)],  # a second roll declaration: matched, no delay
                [("roll", 350.0, 330.0, "small"), ("yaw", 320.0, 300.0),  # wrong axis
                 ("pitch", 500.0, 490.0)],  # removal 400 + grace 60 < 500: false alarm
                [("yaw", 10.0, 5.0)]]       # fault-free scenario: false alarm
    declared = [[Declaration(*d) for d in ds] for ds in declared]
    sc = score(scs, declared, grace_min=60.0)
    assert sc.n_faults == 4 and sc.detection_rate == 0.75
    assert sc.by_class[("vbus", "medium")][:2] == (1, 0.0)
    assert sc.by_class[("vbus", "small")][:3] == (1, 1.0, 10.0)
    assert np.isnan(sc.by_class[("current", "medium")][1])
    assert sc.median_delay_min == 30.0 and sc.p90_delay_min == pytest.approx(46.0)
    assert sc.false_alarms == 3
    # scenario 1: 3 axes x 160 min windows; scenario 2: one 160-min window; scenario 3: none
    free_h = (3 * 600 - 3 * 160 + 3 * 600 - 160 + 3 * 600) / 60
    assert sc.fault_free_hours == pytest.approx(free_h)
    assert sc.false_alarms_per_1000h == pytest.approx(3000 / free_h)
    assert sc.isolation_accuracy == pytest.approx(4 / 5)  # yaw at 320 is in roll's window
    assert sc.isolation_errors == 1
    assert sc.magnitude_accuracy == pytest.approx(2 / 3)
    md = sc.to_markdown()
    assert "| detection rate | 0.750 |" in md and "| vbus | small | 1 | 1.000 | 10.0 |" in md


def test_score_merges_overlapping_windows_and_clips_at_the_end():
    s = scenario(Fault("yaw", "vbus", 1.0, 100.0, 200.0), Fault("yaw", "current", 0.1, 150, 580))
    sc = score([s], [[]], grace_min=60.0)
    assert sc.detection_rate == 0.0 and sc.false_alarms == 0
    assert sc.fault_free_hours == pytest.approx((3 * 600 - 500) / 60)
    assert np.isnan(sc.median_delay_min) and np.isnan(sc.isolation_accuracy)


def test_events_from_decision_rising_edges():
    flag = np.array([[1, 1, 0, 0, 1, 1, 1, 0], [0, 0, 0, 1, 0, 0, 0, 0]], bool)
    onset = np.where(flag, np.array([[-1.0, -1, -1, -1, 0.2, 0.2, 0.2, -1],
                                     [-1, -1, -1, 0.1, -1, -1, -1, -1]]), -1.0)
    onset[0, :2] = 0.0
    t = np.arange(8) * 0.1
    dec = AxisView(flag * 1.0, flag * 1.0, flag * 0.0, flag, flag, onset, flag * 2.0, t)
    assert events_from_decision(dec, 0) == [(0.0, 0.0), (pytest.approx(0.4), 0.2)]
    assert events_from_decision(dec, 1) == [(pytest.approx(0.3), 0.1)]
