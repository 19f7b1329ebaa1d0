"""Tables 4.1-4.5 machinery on synthetic in-loop records with known answers."""

import numpy as np
import pytest

from acsflow.fdi.reports import tables
from acsflow.fdi.scenarios import parameters
from acsflow.fdi.signals import Sweep
from acsflow.fdi.studies import one_axis

T = 2000  # 200 min of 6-s samples


def _sweep(shift_from_min, kind="vbus", ripple=1.0):
    """Two runs at 5 deg as a detector logs them: the filtered residual sits at 0 inside a
    +-0.1 band; in the second run it is 1 from ``shift_from_min`` on. The flags are the
    PersistenceDecision's (20 min)."""
    t = (np.arange(T) + 1) * 6.0
    filtered = np.zeros((2, T))
    filtered[1, t / 60.0 >= shift_from_min] = 1.0
    outside = (np.abs(filtered) > 0.1) * 1.0
    flag = outside * (t / 60.0 >= shift_from_min + 20.0 - 1e-9)  # 20 min outside
    start = np.where(outside > 0, shift_from_min, -1.0)
    cases = [parameters.one_axis(one_axis.case("yaw", 5.0, fault=(kind, v), ripple_scale=ripple),
                                 T / 10.0) for v in (5.0, 3.0)]  # what the Sweep keeps
    sig = {"detect.filtered": filtered, "detect.upper": np.full((2, T), 0.1),
           "detect.lower": np.full((2, T), -0.1), "detect.outside": outside,
           "detect.flag": flag, "detect.onset_min": start,
           "detect.severity": np.where(flag > 0.5, 3.0, 0.0)}  # large while flagged
    return Sweep(t, sig, cases, 6.0)


def test_fault_table_phases_and_declaration():
    sw = _sweep(shift_from_min=110.0)
    rows = tables.fault_table(sw, "vbus")
    cell = {(r["to_value"], r["phase"]): r for r in rows}
    assert cell[5.0, "TP"]["status"] == cell[5.0, "SS"]["status"] == "UD"
    tp = cell[3.0, "TP"]
    assert tp["status"] == "D" and tp["delay_min"] == pytest.approx(10.0, abs=0.11)
    assert cell[3.0, "IP"]["status"] == "D" and cell[3.0, "IP"]["delay_min"] == 0.0
    assert cell[3.0, "SS"]["text"] == "D"
    # 20-min persistence: flagged 20 min after the excursion began
    assert cell[3.0, "SS"]["declared_min"] == pytest.approx(130.0, abs=0.11)
    s = tables.summary(rows, "vbus")
    assert s[3.0]["steady_detected"] == 1 and s[5.0]["steady_detected"] == 0


def test_markdown_puts_the_thesis_cell_under_ours():
    rows = tables.fault_table(_sweep(110.0), "vbus")
    thesis = {(5.0, 3.0, "TP"): "D with 2.2min delay"}
    text = tables.markdown(rows, "vbus", thesis)
    assert "D with 10.0 min delay<br>*D with 2.2min delay*" in text
    assert text.count("| 5 deg |") == 3  # one row per phase


def test_thesis_reference_table_is_read():
    cells = tables.thesis_cells("vbus", "recall")
    if not cells:
        pytest.skip("../shared/reference/thesis_tables not present")
    assert cells[2.5, 2.0, "TP"] == "D with 0.7min delay"
    assert len(cells) == 11 * 5 * 3  # 11 setpoints x 5 fault columns x 3 phases


def test_excursions_and_robustness_rows():
    t = np.arange(10.0)
    out = np.array([0, 1, 1, 0, 0, 1, 0, 0, 1, 1], bool)
    assert tables.excursions(t, out) == [(1.0, 3.0), (5.0, 6.0), (8.0, 9.0)]
    sw = _sweep(shift_from_min=150.0, ripple=1.3)
    rows = tables.robustness_rows(sw)
    assert rows[0]["noise_increase_pct"] == 30 and rows[0]["excursions"] == 0
    assert rows[1]["excursions"] == 1 and rows[1]["false_alarm"]
    assert rows[1]["longest_min"] == pytest.approx(50.0, abs=0.2)
    md = tables.robustness_markdown(rows)
    assert "| +30 % |" in md and "none" in md.splitlines()[-1]


def test_scenario_builders_cover_the_thesis_grid():
    assert one_axis.SETPOINTS == tuple(np.arange(2.5, 7.51, 0.5))
    assert len(one_axis.fault_cases("yaw", "current")) == 11 * 7
    checks = one_axis.check_cases("roll")
    assert len(checks) == 11 * 10 and len({c.seed for c in checks}) == 10
    speeds = np.array([c.axes[0].omega0 for c in checks])
    assert speeds.min() >= 20.0 and speeds.max() <= 30.0 and speeds.std() > 2.0
    assert all(parameters.one_axis(c, 200.0)["inertia"] == 17.0 for c in checks)
    (f,) = one_axis.fault_cases("yaw", "vbus")[1].faults  # permanent: removed after the run
    assert f.removal_min is None
    assert parameters.one_axis(one_axis.fault_cases("yaw", "vbus")[1], 200.0)[
        "vbus_faults"] == [[100.0, 201.0, f.value]]
