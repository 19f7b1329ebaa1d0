"""The main job (`make demo`) end to end on the first 400 minutes of F1 case 1."""

import os

import numpy as np

from acsflow import demo
from acsflow.runtime.streaming import read_rrd


def test_demo_declares_the_yaw_fault_and_writes_its_files(tmp_path, capsys):
    assert demo.main(str(tmp_path), duration_min=400.0) == 0
    out = capsys.readouterr().out
    # F1-1: V_bus 8 -> 4 V on yaw at 100-200 min is declared; F1-2 (8 -> 5 V) is not
    row = next(line for line in out.splitlines() if line.startswith("| yaw | V_bus 8 -> 4 V"))
    declared = float(row.split("|")[5])
    assert 100.0 + 20.0 <= declared <= 160.0  # 20-min persistence after the onset at 100
    assert "| yaw | V_bus 8 -> 5 V | 300 | 400 | not declared" in out
    assert "declared 1 of 2 faults, 0 false alarms" in out
    for name in ("demo.npz", "demo.rrd", "demo.png"):
        assert os.path.getsize(tmp_path / name) > 0
    with np.load(tmp_path / "demo.npz") as z:
        flag, t = z["yaw_flag"], z["time_s"] / 60.0
        assert t[np.argmax(flag)] == declared and not z["roll_flag"].any()
    recorded = read_rrd(str(tmp_path / "demo.rrd"))
    tr, rflag = recorded["/demo/F1_case1/yaw/fdi/flag"]
    np.testing.assert_array_equal(rflag[:, 0], flag)
    assert "/demo/F1_case1/pitch/bus/v_bus" in recorded
