"""``acsflow run`` of the F1 pattern: per-wheel Rerun recording with its blueprint, the
declarations in --out, identical to those of the ``acsflow fdi case`` path, and the
attitude held within 0.2 deg where settled and fault-free (``python
tests/fdi/test_fdi_run.py f1.npz`` checks a whole 3000-min run the same way)."""

import os
import sys

import numpy as np
import pytest
import yaml

from acsflow.cli import main
from acsflow.fdi.decision import scoring, views
from acsflow.fdi.plant import AXES
from acsflow.fdi.scenarios import parameters
from acsflow.fdi.scenarios.sweep import simulate
from acsflow.fdi.studies import three_axis
from acsflow.runtime.results import Results
from acsflow.runtime.streaming import read_blueprint, read_layout, read_rrd, read_series_names

DURATION_S = 9000.0  # 150 min: F1-1 (8 -> 4 V on yaw, 100-200 min) is declared
SETTLE_MIN = 5.0      # after a setpoint change
RECOVER_MIN = 60.0    # after a fault's removal (a non-compensable fault lets the body drift)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("f1")
    rrd, npz = str(folder / "f1.rrd"), str(folder / "f1.npz")
    code = main(["run", three_axis.pattern_path("F1"), "--duration", str(DURATION_S),
                 "--rerun", rrd, "--out", npz, "--quiet"])
    assert code == 0
    return rrd, npz, str(folder)


def test_out_keeps_the_declarations_of_the_case_path(run):
    _, npz, folder = run
    declared = Results.load(npz).meta["fdi_declarations"]
    (yaw,) = declared[0]  # one scenario, one declaration: yaw, F1-1
    assert yaw["axis"] == "yaw" and 100.0 < yaw["onset_min"] < yaw["time_min"] < 125.0
    assert yaw["time_min"] - yaw["onset_min"] == pytest.approx(20.0)  # the persistence
    case = parameters.acs(three_axis.case_scenario("F1", 1), DURATION_S / 60.0)
    sw = simulate(three_axis.pattern_path("F1"), [case],
                  DURATION_S, signals=three_axis.ACS_SIGNALS + three_axis.FDI_SIGNALS,
                  cache_dir=os.path.join(folder, "cache"), label="case", progress=False)
    assert [{k: getattr(d, k) for k in yaw} for d in scoring.declarations(views.views(sw), 0)] \
        == declared[0]


def test_recording_has_each_wheel_with_its_blueprint(run):
    """A grid per scenario: a column per wheel, rows attitude [deg], residual [µN·m],
    faults [1], every view the whole run; a last tab with every logged signal."""
    rrd, _, _ = run
    tabs = read_layout(rrd)["children"]
    assert [t["name"] for t in tabs] == ["F1", "logged signals"]
    grid = tabs[0]
    assert grid["kind"] == "grid" and grid["grid_columns"] == 3
    assert [v["name"] for v in grid["children"]] == [
        f"{a}{w}: {v}" for w, v in (("", "attitude, setpoint [deg]"),
                                    (", detector", "filtered residual, thresholds [µN·m]"),
                                    (", detector", "fault applied, flag, declared [1]"))
        for a in AXES]
    assert all(v["time_ranges"] == [("sim_time", "infinite", "infinite")]
               for t in tabs for v in t["children"])
    bp = read_blueprint(rrd)
    assert "acs [rad/s]" in bp and "acs [A]" in bp   # one unit per view
    series = read_rrd(rrd)
    t, applied = series["/F1/yaw/fdi/faults/applied"]
    np.testing.assert_array_equal(t[applied[:, 0] > 0] / 60.0, np.arange(1000, 1501) / 10.0)
    t, declared = series["/F1/yaw/fdi/faults/declared"]
    assert np.count_nonzero(declared) == 1
    for axis in ("roll", "pitch"):
        assert not series[f"/F1/{axis}/fdi/faults/flag"][1].any()  # healthy wheels, no flag
    t, sp = series["/F1/yaw/attitude/setpoint"]
    assert sp[-1, 0] == pytest.approx(3.0)  # F1's first setpoint, deg
    _, lo = series["/F1/yaw/fdi/residual/lower"]
    _, hi = series["/F1/yaw/fdi/residual/upper"]
    assert (lo[1:] < hi[1:]).all()  # a band
    names = read_series_names(rrd)
    assert names["/F1/yaw/fdi/residual/filtered"] == ["yaw filtered residual [µN·m]"]


def settled_errors_deg(path: str) -> dict[str, tuple[float, float]]:
    """Per axis of the F1 run in ``path``: (max |angle - setpoint| [deg] where settled
    after every setpoint change and clear of every fault until RECOVER_MIN after its
    removal, the fraction of the run that is)."""
    with open(three_axis.pattern_path("F1"), encoding="utf-8") as fh:
        p = yaml.safe_load(fh)["parameters"]
    res = Results.load(path)
    t_min = res.time / 60.0
    out = {}
    for i, axis in enumerate(AXES):
        mask = t_min >= SETTLE_MIN
        for c in p["changes_min"]:
            mask &= ~((t_min >= c) & (t_min < c + SETTLE_MIN))
        for onset, removal, _ in p[f"{axis}_vbus_faults"] + p[f"{axis}_current_faults"]:
            mask &= ~((t_min >= onset) & (t_min < removal + RECOVER_MIN))
        err = res["acs.angle"][:, 0, i] - res["acs.setpoint"][:, 0, i]
        out[axis] = float(np.degrees(np.max(np.abs(err[mask])))), float(mask.mean())
    return out


def test_attitude_held_where_settled_and_fault_free(run):
    """5-100 min of F1 (setpoint 3 deg, before F1-1): every axis within 0.2 deg."""
    _, npz, _ = run
    errors = settled_errors_deg(npz)
    assert all(share > 0.6 for _, share in errors.values()), errors
    assert all(np.isfinite(e) and e < 0.2 for e, _ in errors.values()), errors


if __name__ == "__main__":  # a whole run: acsflow run diagrams/patterns/F1.yaml --out f1.npz
    print(settled_errors_deg(sys.argv[1]))

