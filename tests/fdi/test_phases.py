"""Phase classification of fault runs (thesis Tables 4.1-4.4) on hand-made records."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from acsflow.fdi.reports.phases import Cell, cell_text, classify, classify_batch

T = np.arange(2001) * 0.1  # 0 ... 200 min every 6 s


def outside(*intervals, t=T):
    """Outside on the union of [a, b) intervals (b = None: to the record end)."""
    m = np.zeros(t.shape, bool)
    for a, b in intervals:
        m |= (t >= a - 1e-9) & (t < (np.inf if b is None else b) - 1e-9)
    return m


def by_phase(cells):
    return {c.phase: c for c in cells}


def test_undetected_everywhere():
    cells = classify(T, outside())
    assert [c.phase for c in cells] == ["TP", "IP", "SS"]
    assert [c.start_min for c in cells] == [100.0, 120.0, 160.0]
    assert all(c == Cell(c.phase, "UD", None, None, None, None, c.start_min) for c in cells)
    assert {cell_text(c) for c in cells} == {"UD"}


def test_detected_in_tp_stays_outside():
    c = by_phase(classify(T, outside((104.4, None))))
    assert c["TP"].status == "D" and c["TP"].delay_min == pytest.approx(4.4)
    assert c["TP"].detect_after_min == pytest.approx(104.4)
    assert cell_text(c["TP"]) == "D with 4.4 min delay"
    for p, start in (("IP", 120.0), ("SS", 160.0)):
        assert (c[p].status, c[p].delay_min, c[p].detect_after_min) == ("D", 0.0, start)
        assert cell_text(c[p]) == "D"


def test_ambiguous_in_ip_as_in_table_4_1():
    c = by_phase(classify(T, outside((104.4, 125.2), (131.3, None))))
    ip = c["IP"]
    assert ip.status == "D_ambiguous" and ip.delay_min == 0.0
    assert ip.ambiguous_from_min == pytest.approx(125.2)
    assert ip.ambiguous_to_min == pytest.approx(131.3)
    assert ip.detect_after_min == pytest.approx(131.3)
    assert cell_text(ip) == "D but ambiguous from t = 125.2 min to t = 131.3 min (6.1 min)"
    assert c["TP"].status == "D" and c["SS"].status == "D"


def test_several_gaps_span_first_return_to_final_run():
    ip = by_phase(classify(T, outside((100, 125), (127, 130), (140, None))))["IP"]
    assert (ip.ambiguous_from_min, ip.ambiguous_to_min) == pytest.approx((125.0, 140.0))
    assert ip.detect_after_min == pytest.approx(140.0)


def test_detected_after_in_ip():
    c = by_phase(classify(T, outside((155.3, None))))
    assert c["TP"].status == "UD"
    ip = c["IP"]
    assert ip.status == "D" and ip.delay_min == pytest.approx(35.3)
    assert ip.detect_after_min == pytest.approx(155.3)
    assert cell_text(ip) == "D after t = 155.3 min (35.3 min delay)"


def test_detected_with_delay_in_ss():
    ss = by_phase(classify(T, outside((175.5, None))))["SS"]
    assert ss.status == "D" and ss.delay_min == pytest.approx(15.5)
    assert cell_text(ss) == "D with 15.5 min delay t = 175.5 min"


def test_open_ended_ambiguity_in_ss():
    ss = by_phase(classify(T, outside((164.4, 188.9))))["SS"]
    assert ss.status == "D_ambiguous" and ss.delay_min == pytest.approx(4.4)
    assert ss.ambiguous_from_min == pytest.approx(188.9)
    assert ss.ambiguous_to_min is None and ss.detect_after_min is None
    assert cell_text(ss) == ("D with 4.4 min delay t = 164.4 min but ambiguous after "
                             "t = 188.9 min")


def test_ambiguity_ends_after_the_phase_end_with_look_ahead():
    out = outside((102.2, 129.6), (160.9, None))
    c = by_phase(classify(T, out))
    ip = c["IP"]
    assert ip.status == "D_ambiguous" and ip.detect_after_min is None
    assert (ip.ambiguous_from_min, ip.ambiguous_to_min) == pytest.approx((129.6, 160.9))
    assert cell_text(ip) == "D but ambiguous from t = 129.6 min to t = 160.9 min (31.3 min)"
    assert c["SS"].status == "D" and c["SS"].delay_min == pytest.approx(0.9)
    ip_local = by_phase(classify(T, out, look_ahead=False))["IP"]
    assert ip_local.ambiguous_to_min is None
    # no later exit in the record: open even with look-ahead
    assert by_phase(classify(T, outside((102.2, 129.6))))["IP"].ambiguous_to_min is None


def test_onset_shifts_the_phases():
    t = np.arange(9001) * 0.1
    c = by_phase(classify(t, outside((703.0, None), t=t), onset_min=700.0))
    assert [c[p].start_min for p in ("TP", "IP", "SS")] == [700.0, 720.0, 760.0]
    assert c["TP"].delay_min == pytest.approx(3.0)


def test_outside_before_the_onset_is_ignored():
    tp = by_phase(classify(T, outside((50, 100), (110, None))))["TP"]
    assert tp.status == "D" and tp.delay_min == pytest.approx(10.0)


def test_empty_phase_raises():
    with pytest.raises(ValueError, match="SS"):
        classify(T[T < 150], outside()[T < 150])


def test_record_shorter_than_the_phase_uses_its_samples():
    t = T[T <= 140]
    ip = by_phase(classify(t, outside((130, None), t=t), phases=(("IP", 20, 60),)))["IP"]
    assert ip.status == "D" and ip.delay_min == pytest.approx(10.0)
    assert ip.detect_after_min == pytest.approx(130.0)


def test_batch_matches_rows_and_takes_per_row_onsets():
    rows = np.stack([outside((104.4, None)), outside(), outside((150, 170))])
    assert classify_batch(T, rows) == [classify(T, row) for row in rows]
    shifted = classify_batch(T, rows[:2], onset_min=[100.0, 90.0])
    assert shifted[1] == classify(T, rows[1], onset_min=90.0)
    with pytest.raises(ValueError):
        classify(T, rows)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.booleans(), min_size=31, max_size=31))
def test_statuses_are_consistent_with_outside(flags):
    t = np.arange(31.0)
    out = np.array(flags)
    phases = (("A", 0, 10), ("B", 10, 20), ("C", 20, np.inf))
    for cell in classify(t, out, onset_min=0.0, phases=phases):
        a = cell.start_min
        o = out[(t >= a) & (t < a + 10 if cell.phase != "C" else t >= a)]
        assert (cell.status == "UD") == (not o.any())
        if cell.status == "UD":
            continue
        first = int(np.argmax(o))
        assert cell.delay_min == (first if first else 0.0)
        assert (cell.status == "D") == bool(o[first:].all())
        assert (cell.detect_after_min is None) == (not o[-1])
        if cell.status == "D_ambiguous":
            gap = int(cell.ambiguous_from_min)
            assert a + first < gap < a + len(o) and not out[gap] and out[gap - 1]
            end = int(a) + len(o)
            if o[-1]:
                k = int(cell.ambiguous_to_min)
                assert k == cell.detect_after_min and out[k:end].all() and not out[k - 1]
            elif cell.ambiguous_to_min is None:
                assert not out[end:].any()
            else:
                k = int(cell.ambiguous_to_min)
                assert k >= end and out[k] and not out[end:k].any()
