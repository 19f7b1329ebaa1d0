"""Three-axis FDI helpers: case fault rows, truth, matching declarations, magnitude class."""

import numpy as np

from acsflow.fdi.decision import views
from acsflow.fdi.plant import AXES
from acsflow.fdi.scenarios import parameters
from acsflow.fdi.studies import three_axis
from acsflow.fdi.vocabulary import Declaration, Fault, match


def test_case_rows_put_the_faults_on_the_faulty_wheels_only():
    rows = {c: parameters.acs(three_axis.case_scenario("F1", c), 3000.0) for c in (1, 2, 3)}
    assert rows[2]["yaw_vbus_faults"] == [] and len(rows[2]["roll_vbus_faults"]) == 5
    assert rows[1]["pitch_current_faults"] == [] and len(rows[3]["pitch_current_faults"]) == 4
    assert rows[1]["yaw_vbus_faults"][0] == [100.0, 200.0, 4.0]  # F1-1, from F1.yaml
    assert set(rows[1]) == {f"{a}_{k}_faults" for a in AXES for k in ("vbus", "current")}


def test_truth_lists_every_fault_of_the_case_by_onset():
    t3 = three_axis.truth("F1", 3)
    assert len(t3) == 27 and {f.axis for f in t3} == set(AXES)
    assert [f.onset_min for f in t3] == sorted(f.onset_min for f in t3)
    assert {f.axis for f in three_axis.truth("F2", 2)} == {"roll", "pitch"}


def test_isolation_faults_past_the_run_are_never_removed():
    assert three_axis.isolation_faults() == [Fault("roll", "vbus", 3.0, 80.0),
                                             Fault("pitch", "current", 0.3, 120.0)]


def test_match_counts_repeats_as_the_same_fault_and_others_as_false_alarms():
    faults = [Fault("yaw", "vbus", 3.0, 100.0, 200.0), Fault("pitch", "vbus", 3.0, 100.0)]
    declared = [Declaration("yaw", t, t - 20.0) for t in (190.0, 120.0, 300.0)] + [
        Declaration("roll", 130.0, 110.0), Declaration("pitch", 900.0, 880.0)]
    pairs, extra = match(declared, faults)
    assert pairs[0].declaration.time_min == 120.0 and pairs[0].delay_min == 20.0
    assert pairs[1].declaration.time_min == 900.0  # never removed: its window never closes
    assert [(d.axis, d.time_min) for d in extra] == [("roll", 130.0), ("yaw", 300.0)]


def _view(filtered, flag, onset, t, severity=None):
    up, lo = np.ones_like(filtered), -np.ones_like(filtered)
    severity = np.where(flag, 2.0, 0.0) if severity is None else severity
    return views.AxisView(filtered, up, lo, np.abs(filtered) > 1, flag, onset, severity, t)


def test_declared_gives_time_onset_and_magnitude_class():
    t = np.arange(1, 601) * 0.1  # 60 min
    r = np.where(t > 10.0, 50.0, 0.0)[None, :]  # 50 half-widths above the band's middle
    flag = (t >= 30.1 - 1e-9)[None, :]
    onset = np.where(t > 10.0, 10.1, -1.0)[None, :]  # PersistenceDecision's onset_min
    (d,) = _view(r, flag, onset, t).declared(0, "yaw")
    assert abs(d.onset_min - 10.1) < 1e-9 and abs(d.time_min - 30.1) < 1e-9
    assert d.axis == "yaw"
    assert d.magnitude == "medium"  # the block's severity outport (2) at the declaration
    (d,) = _view(r, flag, onset, t, np.where(flag, 3.0, 0.0)).declared(0, "yaw")
    assert d.magnitude == "large"
    assert _view(r, flag, onset, t).first_flag_min(after_min=20.0)[0] == t[300]


def test_views_read_the_logged_detector_outputs_of_each_wheel(tmp_path):
    """fdi.* 3-vectors (diagrams/fdi/acs.yaml) -> one view per wheel; the scored rows and
    the CSV name each fault."""
    from acsflow.fdi.decision import scoring
    from acsflow.fdi.signals import Sweep

    n = 600
    t = np.arange(1, n + 1) * 0.1
    flag = np.zeros((1, n, 3))
    flag[0, 300:400, 2] = 1.0  # yaw flagged 30.1-40.0 min
    flag[0, 500:, 0] = 1.0     # roll from 50.1 min
    onset = np.where(flag > 0.5, np.where(np.arange(n)[None, :, None] < 450, 10.1, 30.1), -1.0)
    sig = {"fdi.filtered": 5.0 * flag, "fdi.upper": np.ones((1, n, 3)),
           "fdi.lower": -np.ones((1, n, 3)), "fdi.outside": flag, "fdi.flag": flag,
           "fdi.onset_min": onset, "fdi.severity": 1.0 * flag}
    decided = views.views(Sweep(t * 60.0, sig, [{}], 6.0))
    got = scoring.declarations(decided, 0)
    assert [(d.axis, round(d.time_min, 1)) for d in got] == [("yaw", 30.1), ("roll", 50.1)]
    truth = [Fault("yaw", "vbus", 4.0, 20.0, 60.0)]
    faults, extra = scoring.rows(decided, 0, truth)
    assert faults[0].declared_min == got[0].time_min and faults[0].excursion_min == 10.1
    assert [(a.axis, round(a.declared_min, 1)) for a in extra] == [("roll", 50.1)]
    scoring.write_csv(faults, str(tmp_path / "f.csv"))
    assert (tmp_path / "f.csv").read_text().splitlines()[0].startswith("scenario,axis,kind")


def test_slot_takes_committed_curves_per_axis():
    """``--curves models/{axis}_envelope_thresholds.npz``: each axis's own file in its
    detector's slot, no design runs; a missing file is a one-line error."""
    import os

    import pytest

    from acsflow.fdi.observers.detectors import Detector
    from acsflow.runtime.manifest import REPO

    pattern = os.path.join(REPO, "models", "{axis}_envelope_thresholds.npz")
    over = three_axis.slot(Detector.named("atdnn_envelope"), progress=False, curves=pattern)
    for axis in AXES:
        assert over[f"fdi.{axis}_curves"] == pattern.format(axis=axis)
        assert over[f"fdi.{axis}_model"].endswith(f"{axis}_envelope.npz")
    with pytest.raises(ValueError, match="no such threshold curves file"):
        three_axis.slot(Detector.named("atdnn_envelope"), curves="/nowhere/{axis}.npz")


def test_case_curves_without_a_detector_is_one_line(capsys):
    from acsflow import cli

    assert cli.main(["fdi", "case", "F1", "--curves", "models/{axis}_thresholds.npz"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--curves needs --detector" in err
