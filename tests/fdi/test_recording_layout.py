"""FDI recordings as the viewer lays them out, read back from the .rrd: a tab per run, a
grid with a column per axis and a row per quantity, one unit per view, every view the whole
run, the residual views' value range fitted to the run, series named with axis and unit."""

from __future__ import annotations

import numpy as np

from acsflow.fdi.plant import AXES
from acsflow.fdi.reports import recording as rec
from acsflow.runtime.streaming import read_layout, read_rrd, read_series_names

WHOLE_RUN = [("sim_time", "infinite", "infinite")]


def _panels(t, onset_min: float, declared_min: float) -> dict:
    """One axis's panels: a band of +-2 µN·m that is +-50 µN·m for the first 10 min (a
    setpoint change), a residual of 0 that steps to 100 µN·m at the fault."""
    t_min = t / 60.0
    half = np.where(t_min < 10.0, 50e-6, 2e-6)
    filtered = np.where(t_min >= onset_min, 100e-6, 0.0)
    flag = t_min >= declared_min
    applied = t_min >= onset_min
    return {"attitude": {"angle": np.full(t.size, 5.0), "setpoint": np.full(t.size, 5.0)},
            **rec.detector_panels("physics_cusum", filtered, half, -half, flag, applied)}


def test_written_recording_is_a_grid_per_run_with_whole_run_views(tmp_path):
    t = np.arange(0.0, 200 * 60.0 + 1, 6.0)
    runs = {"run1": {a: _panels(t, 100.0, 102.0) for a in AXES},
            "run2": {a: _panels(t, 150.0, 151.0) for a in AXES}}
    path = str(tmp_path / "r.rrd")
    rec.write(path, "study", t, runs, {"physics_cusum": "physics CUSUM"})
    layout = read_layout(path)
    assert layout["kind"] == "tabs" and [c["name"] for c in layout["children"]] == ["run1",
                                                                                   "run2"]
    for tab in layout["children"]:
        assert tab["kind"] == "grid" and tab["grid_columns"] == 3
        views = tab["children"]
        # row-major: a row per quantity, a column per axis
        assert [v["name"] for v in views] == [
            f"{a}{w}: {q}" for w, q in (("", "attitude, setpoint [deg]"),
                                        (", physics CUSUM", "filtered residual, thresholds "
                                                            "[µN·m]"),
                                        (", physics CUSUM", "fault applied, flag, declared "
                                                            "[1]"))
            for a in AXES]
        assert [v["origin"] for v in views[3:6]] == [
            f"/study/{tab['name']}/{a}/physics_cusum/residual" for a in AXES]
        assert all(v["time_ranges"] == WHOLE_RUN for v in views)
        # the residual rows: linthresh = 10 µN·m (4 x the settled 2 µN·m, rounded up to a
        # power of ten); top = 1.5 x 100 + 2 x 10 = 170 µN·m: the first 10 min's +-50 µN·m
        # band is not what scales the view
        for v in views[3:6]:
            assert v["y_range"] == (-170.0, 170.0)
        assert all("y_range" not in v for v in views[:3])
        assert all(v["y_range"] == rec.FLAG_RANGE for v in views[6:])
    series = read_rrd(path)
    tt, declared = series["/study/run2/yaw/physics_cusum/faults/declared"]
    assert tt[declared[:, 0] > 0].tolist() == [151.0 * 60.0]
    _, res = series["/study/run1/roll/physics_cusum/residual/filtered"]
    assert res[-1, 0] == 100.0   # µN·m
    names = read_series_names(path)
    assert names["/study/run1/roll/physics_cusum/residual/upper"] == [
        "roll upper threshold [µN·m]"]
    assert names["/study/run1/roll/attitude/angle"] == ["roll attitude [deg]"]


def test_a_one_axis_run_opens_on_its_wheel_and_one_unit_per_view(tmp_path, monkeypatch):
    """``acsflow run diagrams/fdi/axis.yaml --rerun``: the FDI tab (one column: attitude,
    residual, faults) and the logged signals, one view per block and unit."""
    from acsflow.cli import main
    from acsflow.runtime.manifest import REPO

    monkeypatch.chdir(REPO)
    path = str(tmp_path / "axis.rrd")
    assert main(["run", "diagrams/fdi/axis.yaml", "--duration", "1800", "--quiet",
                 "--rerun", path]) == 0
    fdi, logged = read_layout(path)["children"]
    assert fdi["kind"] == "grid" and fdi["grid_columns"] == 1
    assert [v["name"] for v in fdi["children"]] == [
        "axis: attitude, setpoint [deg]",
        "axis, detector: filtered residual, thresholds [µN·m]",
        "axis, detector: fault applied, flag, declared [1]"]
    lo, hi = fdi["children"][1]["y_range"]
    series = read_rrd(path)
    t, filt = series["/fdi_axis/axis/fdi/residual/filtered"]
    _, up = series["/fdi_axis/axis/fdi/residual/upper"]
    _, low = series["/fdi_axis/axis/fdi/residual/lower"]
    assert (lo, hi) == rec.residual_range(filt[:, 0], up[:, 0], low[:, 0])
    assert logged["name"] == "logged signals"
    names = read_series_names(path)
    for v in logged["children"] + fdi["children"]:
        assert v["time_ranges"] == WHOLE_RUN
    for v in logged["children"]:
        unit = v["name"].rpartition("[")[2].rstrip("]")
        for entity in v["contents"]:   # one unit per view: every series in it has it
            assert all(n.split(" [")[1].startswith(unit) for n in names[entity]), entity
