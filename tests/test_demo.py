"""The main job (`make demo`) end to end on a reduced set of fault-free runs."""

import os

import numpy as np

from acsflow import demo
from acsflow.runtime.results import Results
from acsflow.runtime.streaming import read_rrd


def test_demo_detects_the_fault_and_writes_its_files(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(demo, "HEALTHY_SETPOINTS", (4.0, 6.0))
    monkeypatch.setattr(demo, "SEEDS", (1, 2, 3))
    monkeypatch.setattr(demo, "FIT_SEEDS", (1, 2))
    assert demo.main(str(tmp_path)) == 0
    out = capsys.readouterr().out
    assert "declared: yaw wheel fault at t = " in out
    declared = float(out.split("declared: yaw wheel fault at t = ")[1].split(" min")[0])
    assert demo.FAULT[0] < declared <= demo.FAULT[0] + 40.0  # after the onset, within 40 min
    assert "false alarms on 2 held-out fault-free runs: 0" in out
    for name in ("demo.npz", "demo.rrd", "demo.png"):
        assert os.path.getsize(tmp_path / name) > 0
    results = Results.load(str(tmp_path / "demo.npz"))
    recorded = read_rrd(str(tmp_path / "demo.rrd"))
    t, flag = recorded["/demo/fdi/yaw/flag"]
    assert flag.max() == 1.0 and t[np.argmax(flag[:, 0])] / 60.0 == declared
    angle = recorded["/demo/axis/body/angle"][1][:, 0]
    np.testing.assert_array_equal(angle, results.signals["axis/body.angle"][1:, -1])
