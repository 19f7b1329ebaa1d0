"""The main job (`make demo`) end to end on the first 400 minutes of F1 case 1: both
detectors in the loop of one run, both tables, the recommended chain's result last."""

import os

import numpy as np

from acsflow import demo
from acsflow.runtime.streaming import read_layout, read_rrd


def test_demo_runs_both_detectors_and_ends_with_the_recommended_chain(tmp_path, capsys):
    assert demo.main(str(tmp_path), duration_min=400.0) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    tables = {}
    for name in demo.DETECTORS:
        head = next(i for i, ln in enumerate(lines) if ln.startswith(f"## {name}: "))
        tables[name] = lines[head:head + 12]
    # F1-1: V_bus 8 -> 4 V on yaw at 100-200 min: the thesis rule declares it 20 min after
    # the excursion starts, the CUSUM sooner; F1-2 (8 -> 5 V) is below what either sees
    declared = {}
    for name, table in tables.items():
        row = next(ln for ln in table if ln.startswith("| yaw | V_bus 8 -> 4 V"))
        declared[name] = float(row.split("|")[5])
        assert any(ln.startswith("| yaw | V_bus 8 -> 5 V | 300 | 400 | not declared")
                   for ln in table)
    assert 120.0 <= declared["atdnn"] <= 160.0
    assert 100.0 < declared["physics_cusum"] < declared["atdnn"]
    assert "atdnn: declared 1 of 2 faults, 0 false alarms" in out
    assert lines[-1].startswith("recommended chain, physics_cusum: declared 1 of 2 faults, "
                                "0 false alarms")
    for name in ("demo.npz", "demo.rrd", "demo.png"):
        assert os.path.getsize(tmp_path / name) > 0
    with np.load(tmp_path / "demo.npz") as z:
        t = z["time_s"] / 60.0
        for name in demo.DETECTORS:
            assert t[np.argmax(z[f"{name}_yaw_flag"])] == declared[name]
            assert not z[f"{name}_roll_flag"].any()
        recorded = read_rrd(str(tmp_path / "demo.rrd"))
        _, rflag = recorded["/demo/F1_case1/yaw/physics_cusum/faults/flag"]
        np.testing.assert_array_equal(rflag[:, 0], z["physics_cusum_yaw_flag"])
        _, res = recorded["/demo/F1_case1/yaw/atdnn/residual/filtered"]
        np.testing.assert_allclose(res[:, 0], 1e6 * z["atdnn_yaw_filtered"])  # µN·m
    # the layout: one tab, a column per wheel, rows attitude | per detector residual and
    # faults | wheel speed, every view the whole run
    (tab,) = read_layout(str(tmp_path / "demo.rrd"))["children"]
    assert tab["kind"] == "grid" and tab["grid_columns"] == 3
    names = [v["name"] for v in tab["children"]]
    assert names[:3] == [f"{a}: attitude, setpoint [deg]" for a in ("roll", "pitch", "yaw")]
    assert names[5] == "yaw, thesis ATDNN: filtered residual, thresholds [µN·m]"
    assert names[8] == "yaw, thesis ATDNN: fault applied, flag, declared [1]"
    assert names[11] == "yaw, physics observer + CUSUM: filtered residual, thresholds [µN·m]"
    assert len(names) == 3 * 6
    assert all(v["time_ranges"] == [("sim_time", "infinite", "infinite")]
               for v in tab["children"])
