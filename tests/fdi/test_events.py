"""Table 4.6 events on residuals with closed-form crossings (piecewise linear, exponential).

Event times are sample times (every 0.1 min), i.e. the first sample on the new side: each
is checked to lie in [exact crossing, exact crossing + one sample]. Breakpoints that are
extrema lie on the grid and are exact.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from acsflow.fdi.studies.events import Occurrence, Recovery, fault_events, occurrence, recovery

DT = 0.1
T = np.arange(3001) * DT  # 0 ... 300 min
UP, LO = np.full(T.shape, 1.0), np.full(T.shape, -1.0)


def curve(*points):
    x, y = zip(*points, strict=True)
    return np.interp(T, x, y)


def near(got, exact):
    return got is not None and exact - 1e-9 <= got <= exact + DT + 1e-9


# exceeds the upper bound at 106.075, reenters it at 122.15, exceeds the lower at 142.15
F1_SP3 = curve((0, 0), (100, 0), (112.15, 2), (152.15, -2), (300, -2))
# after the removal at 200: undershoot at 207, enters the lower bound at 207 + 2/s,
# leaves the upper at 207 + 4/s (s = 6.6/26), overshoot at 233, reenters at 233 + 2.6/0.12
S = 6.6 / 26
RECOVERY = curve((0, 0), (100, 0), (100.1, -2), (200, -2), (207, -3), (233, 3.6), (263, 0),
                 (300, 0))


def test_occurrence_upper_then_lower():
    occ = occurrence(T, F1_SP3, UP, LO, 100.0)
    assert occ.detection_bound == "upper"
    assert near(occ.detection_delay_min, 6.075) and occ.to_exceed_upper_min == \
        occ.detection_delay_min
    assert near(occ.to_reenter_min, 22.15)
    assert near(occ.to_exceed_lower_min, 42.15)
    # the first run lasts 16 min (too short); the second is confirmed 20 min after it starts
    assert occ.declaration_delay_min == pytest.approx(occ.to_exceed_lower_min + 20.0)


def test_occurrence_window_end_bounds_the_search():
    occ = occurrence(T, F1_SP3, UP, LO, 100.0, end_min=150.0)
    assert near(occ.to_exceed_lower_min, 42.15) and occ.declaration_delay_min is None
    occ = occurrence(T, F1_SP3, UP, LO, 100.0, end_min=130.0)
    assert occ.to_exceed_lower_min is None and near(occ.detection_delay_min, 6.075)


def test_undetected_occurrence():
    assert occurrence(T, 0.5 * F1_SP3, UP, LO, 100.0) == Occurrence(*[None] * 6)


def test_excursion_carried_over_from_before_the_onset_is_no_crossing():
    # below the band since t = 50; the new fault at 100 drives it up: enters the lower bound
    # at 100 + 40.1/4 and leaves the upper bound at 100 + 3·40.1/4
    r = curve((0, 0), (50, -2), (100, -2), (140.1, 2), (300, 2))
    occ = occurrence(T, r, UP, LO, 100.0)
    assert occ.detection_bound == "upper" and occ.to_exceed_lower_min is None
    assert near(occ.detection_delay_min, 30.075)
    assert occ.declaration_delay_min == pytest.approx(occ.detection_delay_min + 20.0)
    assert occ.to_reenter_min is None


def test_outside_at_the_record_start_is_a_crossing():
    occ = occurrence(T, np.full(T.shape, -2.0), UP, LO, 0.0)
    assert (occ.detection_delay_min, occ.detection_bound) == (0.0, "lower")
    assert occ.declaration_delay_min == pytest.approx(20.0)


def test_recovery_undershoot_crossings_overshoot_reentry():
    rec = recovery(T, RECOVERY, UP, LO, 100.0, 200.0)
    assert rec.side == "lower" and rec.transient_completed
    assert rec.to_undershoot_min == pytest.approx(7.0)
    assert near(rec.to_lower_bound_min, 7 + 2 / S)
    assert near(rec.to_upper_bound_min, 7 + 4 / S)
    assert rec.to_overshoot_min == pytest.approx(33.0)
    assert near(rec.to_reenter_min, 33 + 2.6 / 0.12)


def test_recovery_mirrored_for_an_excursion_above_the_band():
    rec = recovery(T, -RECOVERY, UP, LO, 100.0, 200.0)
    below = recovery(T, RECOVERY, UP, LO, 100.0, 200.0)
    assert rec.side == "upper"
    assert rec.to_upper_bound_min == below.to_lower_bound_min
    assert rec.to_lower_bound_min == below.to_upper_bound_min
    assert (rec.to_undershoot_min, rec.to_overshoot_min, rec.to_reenter_min) == \
        (below.to_undershoot_min, below.to_overshoot_min, below.to_reenter_min)


def test_recovery_cut_by_the_next_event():
    rec = recovery(T, RECOVERY, UP, LO, 100.0, 200.0, end_min=240.0)
    assert rec.to_overshoot_min == pytest.approx(33.0)
    assert rec.to_reenter_min is None and not rec.transient_completed
    rec = recovery(T, RECOVERY, UP, LO, 100.0, 200.0, end_min=230.0)  # still rising
    assert near(rec.to_upper_bound_min, 7 + 4 / S) and rec.to_overshoot_min is None


def test_recovery_with_only_an_undershoot():
    # another fault keeps the residual below the band (Sp2, 1st fault, case 1)
    r = curve((0, 0), (100.1, -2), (200, -2), (225, -3), (300, -1.5))
    assert recovery(T, r, UP, LO, 100.0, 200.0) == Recovery(
        "lower", pytest.approx(25.0), None, None, None, None, False)


def test_exponential_return_without_undershoot_or_overshoot():
    tau = 10.0
    r = np.where(T < 200, -3.0, -3.0 * np.exp(-(T - 200) / tau))
    rec = recovery(T, r, UP, LO, 100.0, 200.0)
    assert rec.to_undershoot_min is None and rec.to_overshoot_min is None
    assert near(rec.to_lower_bound_min, tau * np.log(3.0))
    assert rec.to_reenter_min == rec.to_lower_bound_min and rec.transient_completed
    assert rec.to_upper_bound_min is None


def test_recovery_inside_throughout_and_undetected_fault():
    r = curve((0, 0), (110, 0), (110.1, -2), (150, -2), (150.1, 0), (300, 0))
    rec = recovery(T, r, UP, LO, 100.0, 200.0)
    assert (rec.to_reenter_min, rec.transient_completed, rec.to_undershoot_min) == \
        (0.0, True, None)
    assert recovery(T, 0.4 * r, UP, LO, 100.0, 200.0) is None


def test_fault_events_windows():
    occ, rec = fault_events(T, RECOVERY, UP, LO, 100.0, 200.0, next_event_min=240.0)
    assert occ.detection_delay_min == pytest.approx(0.1) and occ.detection_bound == "lower"
    assert occ.to_exceed_upper_min is None  # the recovery's upper crossing is not searched
    assert rec == recovery(T, RECOVERY, UP, LO, 100.0, 200.0, end_min=240.0)


def test_bad_inputs():
    with pytest.raises(ValueError):
        occurrence(T, RECOVERY[:-1], UP, LO, 100.0)
    with pytest.raises(ValueError, match="no samples"):
        occurrence(T, RECOVERY, UP, LO, 400.0)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-2.0, 2.0), min_size=40, max_size=40), st.integers(0, 39))
def test_detection_is_the_first_exit_after_the_onset(values, onset):
    t, r = np.arange(40.0), np.array(values)
    up, lo = np.ones(40), -np.ones(40)
    out = (r > 1) | (r < -1)
    occ = occurrence(t, r, up, lo, float(onset))
    exits = [k for k in range(onset, 40) if out[k] and (k == 0 or not out[k - 1])
             or (r[k] > 1 and k > 0 and r[k - 1] < -1) or (r[k] < -1 and k > 0 and r[k - 1] > 1)]
    if not exits:
        assert occ.detection_delay_min is None
    else:
        assert occ.detection_delay_min == exits[0] - onset
        assert occ.detection_bound == ("upper" if r[exits[0]] > 1 else "lower")
