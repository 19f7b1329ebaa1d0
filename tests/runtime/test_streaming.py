"""Rerun streaming: an .rrd written during `acsflow run` reads back equal to --out."""

from __future__ import annotations

import os

import numpy as np

from acsflow.cli import main
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.results import Results
from acsflow.runtime.streaming import (
    entity_path,
    read_blueprint,
    read_rrd,
    read_series_names,
    scenario_parts,
)


def files(tmp_path) -> str:
    """top.yaml (noise, a vector, a lag) using sub.yaml (a gain), written by the builder;
    returns top.yaml's path."""
    sub = DiagramBuilder("sub")
    sub.inport("u", "amp.u")
    sub.outport("y", "amp.y")
    sub.add("amp", "Gain", params={"k": 2.0})
    top = DiagramBuilder("stream")
    top.add("clock", "Clock")
    top.add("inner", sub)
    top.add("dist", "Disturbance", params={"sigma": 1.0, "sample_s": 0.05})
    top.add("vec", "Mux")
    top.add("lag", "FirstOrderLag", params={"tau_s": 0.2})
    top.connect("clock.y", "inner.u")
    top.connect("inner.y", "vec.a")
    top.connect("dist.disturbance", "vec.b")
    top.connect("lag.y", "vec.c")
    top.connect("dist.disturbance", "lag.u")
    top.simulation(dt=0.01, duration=1.5, seed=4)
    top.log("all")
    return top.save(str(tmp_path / "top.yaml"))


def run_cli(tmp_path, *extra) -> tuple[Results, dict]:
    rrd, npz = str(tmp_path / "r.rrd"), str(tmp_path / "r.npz")
    assert main(["run", files(tmp_path), "--quiet", "--rerun", rrd, "--out", npz, *extra]) == 0
    assert os.path.getsize(rrd) > 0
    return Results.load(npz), read_rrd(rrd)


def test_entity_path_mirrors_hierarchy():
    assert entity_path("axis", "wheel/rotor.speed", None) == "/axis/wheel/rotor/speed"
    assert entity_path("axis", "body.angle", 1) == "/axis/s1/body/angle"
    assert scenario_parts([{"k": 2.5, "seed": 1}, {"k": 5, "seed": 1}], 2) == [
        "k\\=2.5\\,seed\\=1", "k\\=5\\,seed\\=1"]
    assert scenario_parts([{"k": 1}, {"k": 1}], 2) == ["s0", "s1"]  # not telling them apart
    assert scenario_parts([{"k": 1}], 1) == [None]


def test_rrd_equals_out_signal_by_signal(tmp_path, capsys):
    results, streamed = run_cli(tmp_path)
    assert len(results.time) == 151
    expected = {f"/stream/{k.replace('.', '/')}": k for k in results.signals}
    assert "/stream/inner/amp/y" in expected  # subsystem path in the entity path
    assert set(streamed) == set(expected)
    for path, key in expected.items():
        t, values = streamed[path]
        np.testing.assert_allclose(t, results.time, rtol=0, atol=1e-9)
        want = results[key][:, 0].reshape(len(results.time), -1)
        np.testing.assert_array_equal(values, want)
    assert streamed["/stream/vec/y"][1].shape == (151, 3)


def test_batch_of_two_gives_scenario_paths(tmp_path, capsys):
    results, streamed = run_cli(tmp_path, "--batch", "seed=1,2")
    assert results["lag.y"].shape == (151, 2)
    for b in (0, 1):
        for key in results.signals:
            path = f"/stream/seed\\={b + 1}/{key.replace('.', '/')}"
            t, values = streamed[path]
            np.testing.assert_allclose(t, results.time, rtol=0, atol=1e-9)
            np.testing.assert_array_equal(
                values, results[key][:, b].reshape(len(results.time), -1))
    assert not any(p.startswith("/stream/inner") for p in streamed)
    assert not np.array_equal(streamed["/stream/seed\\=1/dist/disturbance"][1],
                              streamed["/stream/seed\\=2/dist/disturbance"][1])


def test_recording_has_a_blueprint_series_names_and_units(tmp_path, capsys):
    """One view per top-level block/subsystem, every scenario in it, named with units."""
    run_cli(tmp_path, "--grid", "seed=1,2", "--grid", "lag.tau_s=0.2,0.4")
    rrd = str(tmp_path / "r.rrd")
    views = read_blueprint(rrd)
    scen = [f"seed\\={s}\\,lag.tau_s\\={t}" for s in (1, 2) for t in (0.2, 0.4)]
    assert set(views) == {"clock [s]", "inner [s]", "dist [N*m]", "vec [s]", "lag [N*m]"}
    assert views["lag [N*m]"] == [f"/stream/{p}/lag/y" for p in scen]
    assert set(views["dist [N*m]"]) == {f"/stream/{p}/dist/disturbance" for p in scen}
    names = read_series_names(rrd)
    assert names[f"/stream/{scen[3]}/lag/y"] == ["lag.y [N*m] seed=2,lag.tau_s=0.4"]
    assert names[f"/stream/{scen[0]}/vec/y"] == [
        f"vec.y[{c}] [s] seed=1,lag.tau_s=0.2" for c in range(3)]
    assert set(read_rrd(rrd)) == {p for ps in views.values() for p in ps}


# ----- atomic recordings ------------------------------------------------------------------
def leftovers(folder) -> list[str]:
    return sorted(n for n in os.listdir(folder) if ".tmp-" in n)


def test_recording_written_beside_and_renamed_at_close(tmp_path):
    from acsflow.runtime.streaming import RerunSink

    final = tmp_path / "r.rrd"
    sink = RerunSink("atomic", path=str(final))
    results = Results(np.arange(3) * 0.1, {"g.y": np.arange(3.0).reshape(3, 1)}, {"g.y": None})
    sink.write(results, 3)
    assert not final.exists()  # nothing under the final name while the run goes on
    assert len(leftovers(tmp_path)) == 1
    sink.close(results)
    sink.close(results)  # idempotent
    assert final.exists() and leftovers(tmp_path) == []
    t, v = read_rrd(str(final))["/atomic/g/y"]
    np.testing.assert_array_equal(v[:, 0], [0.0, 1.0, 2.0])


def test_interrupted_run_keeps_a_closed_partial_recording(tmp_path, capsys, monkeypatch):
    from acsflow.runtime.streaming import RerunSink

    original = RerunSink.write
    calls = {"n": 0}

    def write(self, results, filled):  # Ctrl-C during the second chunk
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        original(self, results, filled)

    monkeypatch.setattr(RerunSink, "write", write)
    rrd = str(tmp_path / "r.rrd")
    code = main(["run", files(tmp_path), "--quiet", "--backend", "interpreted", "--rerun", rrd,
                 "--set", "simulation.duration=20"])
    out, _ = capsys.readouterr()
    assert code == 130
    assert out.startswith("interrupted: ") and "r.rrd (partial recording)" in out
    assert leftovers(tmp_path) == []
    t, _ = read_rrd(rrd)["/stream/lag/y"]
    assert 0 < len(t) < 2001


def test_nonfinite_run_keeps_a_partial_recording(tmp_path, capsys):
    rrd = str(tmp_path / "r.rrd")
    code = main(["run", files(tmp_path), "--quiet", "--rerun", rrd,
                 "--set", "lag.tau_s=1e-300"])
    _, err = capsys.readouterr()
    assert code == 2
    assert "partial recording up to the failure written to" in err
    assert os.path.exists(rrd) and leftovers(tmp_path) == []


def test_sigterm_mid_run_leaves_no_half_written_file(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    top = files(tmp_path)
    rrd = tmp_path / "r.rrd"
    proc = subprocess.Popen(
        [sys.executable, "-m", "acsflow", "run", top, "--quiet", "--backend", "interpreted",
         "--rerun", str(rrd), "--set", "simulation.duration=5000"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not leftovers(tmp_path):
            time.sleep(0.05)
        time.sleep(1.5)  # well into the run loop
        assert leftovers(tmp_path) and not rrd.exists()
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "partial recording" in out + err, (out, err)
    assert rrd.exists() and leftovers(tmp_path) == []
    t, _ = read_rrd(str(rrd))["/stream/lag/y"]
    assert len(t) > 0
