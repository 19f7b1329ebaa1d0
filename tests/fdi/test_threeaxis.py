"""Three-axis FDI helpers: case fault rows, truth, matching declarations, magnitude class."""

import numpy as np

from acsflow.fdi import threeaxis
from acsflow.fdi.decision import decide
from acsflow.fdi.scoring import match


def test_case_rows_have_one_shape_and_the_right_faulty_wheels():
    rows = {c: threeaxis.case_overrides("F1", c) for c in (1, 2, 3)}
    for key in rows[1]:
        assert {np.shape(rows[c][key]) for c in (1, 2, 3)} == {np.shape(rows[1][key])}
    never = lambda r: all(row[0] >= 1e9 for row in r)  # noqa: E731
    assert never(rows[2]["yaw_vbus_faults"]) and not never(rows[2]["roll_vbus_faults"])
    assert never(rows[1]["pitch_current_faults"]) and not never(rows[3]["pitch_current_faults"])
    assert rows[1]["yaw_vbus_faults"][0] == [100.0, 200.0, 4.0]  # F1-1, from F1.yaml


def test_truth_lists_every_fault_of_the_case_by_onset():
    t3 = threeaxis.truth("F1", 3)
    assert len(t3) == 27 and {f["axis"] for f in t3} == set(threeaxis.AXES)
    assert [f["onset_min"] for f in t3] == sorted(f["onset_min"] for f in t3)
    assert {f["axis"] for f in threeaxis.truth("F2", 2)} == {"roll", "pitch"}


def test_match_counts_repeats_as_the_same_fault_and_others_as_false_alarms():
    faults = [{"axis": "yaw", "onset_min": 100.0, "removal_min": 200.0}]
    declared = [{"axis": "yaw", "time_min": 120.0}, {"axis": "yaw", "time_min": 190.0},
                {"axis": "roll", "time_min": 130.0}, {"axis": "yaw", "time_min": 300.0}]
    pairs, extra = match(declared, faults)
    assert pairs[0][1]["time_min"] == 120.0
    assert [(d["axis"], d["time_min"]) for d in extra] == [("roll", 130.0), ("yaw", 300.0)]


def test_declared_gives_time_onset_and_magnitude_class():
    t = np.arange(1, 601) * 0.1  # 60 min
    r = np.where(t > 10.0, 50.0, 0.0)[None, :]  # 50 half-widths above the band's middle
    up, lo = np.ones_like(r), -np.ones_like(r)
    dec = decide(r, t[None, :], [0.0, 100.0], [1.0, 1.0], [-1.0, -1.0], 6.0, time_min=t)
    view = threeaxis.AxisView(r, up, lo, dec)
    (d,) = view.declared(0)
    assert abs(d["onset_min"] - 10.1) < 1e-9 and abs(d["time_min"] - 30.1) < 1e-9
    assert d["magnitude"] == "medium"


def test_observe_a_confirmed_pair_flags_only_where_both_residuals_persist_outside():
    from acsflow.fdi.detectors import Confirmed, ConfirmedThresholds
    from acsflow.fdi.sweep import Sweep
    from acsflow.fdi.thresholds import Thresholds

    T = 600  # 60 min of 6-s samples
    t_min = np.arange(1, T + 1) * 0.1

    class Fixed:  # a residual generator returning a fixed record
        def __init__(self, start_min, stop_min):
            self.r = np.where((t_min > start_min) & (t_min < stop_min), 5.0, 0.0)[None, :]

        def residual_of(self, command, torque, speed, temperature_c=23.0, sample_s=6.0,
                        clipped=None):
            return self.r

    sw = Sweep(t_min * 60.0, {f"acs.{k}": np.zeros((1, T, 3)) for k in
                              ("command_avg", "torque_avg", "wheel_speed", "setpoint",
                               "clipped_avg")},
               [{}], 6.0)
    band = Thresholds(np.array([0.0, 100.0]), np.zeros(2), np.ones(2), 1.0, -1.0, window=1)
    pair = Confirmed(Fixed(5.0, 50.0), Fixed(20.0, 30.0))  # both outside 20-30 min: 10 min
    views = threeaxis.observe(sw, {"yaw": pair}, {"yaw": ConfirmedThresholds(band, band)})
    assert not views["yaw"].decision.flag.any()  # each alone lasts >= 10 min; together 10
    np.testing.assert_array_equal(views["yaw"].filtered, pair.primary.r)  # the primary shown
    long = Confirmed(Fixed(5.0, 50.0), Fixed(20.0, 55.0))  # both outside from 20.1 to 49.9
    (d,) = threeaxis.observe(sw, {"yaw": long}, {"yaw": ConfirmedThresholds(band, band)})[
        "yaw"].declared(0)
    assert abs(d["onset_min"] - 20.1) < 1e-9 and abs(d["time_min"] - 40.1) < 1e-9


def test_views_of_run_read_the_in_loop_flags_like_the_offline_decision(tmp_path):
    """Declarations from logged fdi.* signals (the blocks' flags) equal those of the
    offline decision on the same residuals; the scored rows and CSV name each fault."""
    from acsflow.fdi import scoring
    from acsflow.fdi.sweep import Sweep
    from acsflow.fdi.thresholds import Thresholds

    rng = np.random.default_rng(4)
    n = 2000
    t = np.arange(1, n + 1) * 0.1
    th = Thresholds(np.arange(0.0, 30.0, 0.1), np.zeros(300), np.full(300, 1.0), 3.0, -3.0,
                    window=25)
    residual = np.cumsum(rng.standard_normal((1, n, 3)), axis=1) * 0.2
    setpoint = np.zeros((1, n, 3))
    sig, offline = {}, {}
    for i, axis in enumerate(threeaxis.AXES):
        d = th.decide(residual[..., i], setpoint[..., i], t)
        from acsflow.fdi.decision import moving_average
        f = moving_average(residual[..., i], th.window)
        offline[axis] = threeaxis.AxisView(f, np.full_like(f, th.upper[-1]),
                                           np.full_like(f, th.lower[-1]), d)
    for key, get in (("filtered", lambda v: v.filtered), ("upper", lambda v: v.upper),
                     ("lower", lambda v: v.lower), ("flag", lambda v: v.decision.flag * 1.0),
                     ("residual", lambda v: v.filtered)):
        sig[f"fdi.{key}"] = np.stack([get(offline[a]) for a in threeaxis.AXES], axis=-1)
    sw = Sweep(t * 60.0, sig, [{}], 6.0)
    loop = threeaxis.views_of_run(sw)
    want = scoring.declarations(offline, 0)
    assert want and scoring.declarations(loop, 0) == want
    truth = [{"axis": "yaw", "kind": "vbus", "value": 4.0, "onset_min": 0.0,
              "removal_min": 1e9}]
    faults, extra = scoring.rows(loop, 0, truth)
    assert faults[0].axis == "yaw" and faults[0].declared_min == min(
        d["time_min"] for d in want if d["axis"] == "yaw")
    assert len(extra) == sum(d["axis"] != "yaw" for d in want)
    scoring.write_csv(faults, str(tmp_path / "f.csv"))
    assert (tmp_path / "f.csv").read_text().splitlines()[0].startswith("scenario,axis,kind")
