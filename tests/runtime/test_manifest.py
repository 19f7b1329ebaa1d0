"""Result manifests (runtime/manifest.py) and `acsflow rerun`: run, rerun, bit-identical."""

from __future__ import annotations

import hashlib
import os

import numpy as np

from acsflow.cli import main
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.manifest import compare_results
from acsflow.runtime.results import Results


def files(tmp_path) -> str:
    """top.yaml (noise, a unit-carrying gain, parameters) using sub.yaml (a gain), written
    by the builder; returns top.yaml's path."""
    sub = DiagramBuilder("sub")
    k = sub.parameter("k", 2.0)
    sub.inport("u", "amp.u")
    sub.outport("y", "amp.y")
    sub.add("amp", "Gain", params={"k": k})
    top = DiagramBuilder("manifest")
    tau = top.parameter("tau", 0.2)
    top.add("clock", "Clock")
    top.add("per_s", "Gain", params={"k": "1 N*m/s"})  # clock [s] -> N*m, the unit of dist
    top.add("inner", sub)
    top.add("dist", "Disturbance", params={"sigma": 1.0, "sample_s": 0.05})
    top.add("lag", "FirstOrderLag", params={"tau_s": tau})
    top.add("add", "Sum")
    top.connect("clock.y", "per_s.u")
    top.connect("per_s.y", "inner.u")
    top.connect("inner.y", "add.a")
    top.connect("dist.disturbance", "add.b")
    top.connect("add.y", "lag.u")
    top.simulation(dt=0.01, duration=0.5, seed=3)
    top.log("all")
    return top.save(str(tmp_path / "top.yaml"))


def sha(path) -> str:
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def run(tmp_path, capsys, *extra) -> tuple[str, Results]:
    out = str(tmp_path / "r.npz")
    argv = ["run", files(tmp_path), "--quiet", "--out", out, "--batch", "seed=5,6",
            "--set", "inner.k=3", "--batch", "lag.tau_s=0.1,0.3", *extra]
    assert main(argv) == 0
    capsys.readouterr()
    return out, Results.load(out)


def test_manifest_records_what_made_the_results(tmp_path, capsys):
    out, r = run(tmp_path, capsys, "--backend", "interpreted", "--duration", "0.3")
    m = r.meta["manifest"]
    top, sub = str(tmp_path / "top.yaml"), str(tmp_path / "sub.yaml")
    assert m["diagram"]["files"] == {top: sha(top), sub: sha(sub)}
    assert len(m["diagram"]["sha256"]) == 64
    assert m["seeds"] == [5, 6]
    assert m["overrides"] == {"set": ["inner.k=3"], "batch": ["seed=5,6", "lag.tau_s=0.1,0.3"]}
    assert m["run"]["backend"] == "interpreted" and m["run"]["duration"] == 0.3
    assert m["parameters"]["inner/amp"] == [{"k": 3}, {"k": 3}]
    assert [p["tau_s"] for p in m["parameters"]["lag"]] == [0.1, 0.3]
    assert m["parameters"]["dist"][0]["sample_s"] == 0.05
    assert m["packages"]["numpy"] == np.__version__
    assert set(m["packages"]) >= {"numpy", "scipy", "control", "networkx", "numba", "rerun-sdk",
                                  "torch"}
    assert m["python"]["version"].count(".") == 2
    git = m["git"]
    assert git is None or (len(git["revision"]) == 40 and isinstance(git["dirty"], bool))
    assert m["command"][:2] == ["acsflow", "run"] and "--batch" in m["command"]


def test_rerun_is_bit_identical(tmp_path, capsys):
    out, old = run(tmp_path, capsys)
    new = str(tmp_path / "again.npz")
    code = main(["rerun", out, "--out", new])
    stdout, err = capsys.readouterr()
    assert code == 0, err
    assert stdout.splitlines()[-1].startswith("identical: ")
    again = Results.load(new)
    assert compare_results(old, again) is None
    assert again.meta["manifest"]["overrides"] == old.meta["manifest"]["overrides"]
    assert again["dist.disturbance"].shape == (51, 2)


def test_rerun_reports_a_difference(tmp_path, capsys):
    out, _ = run(tmp_path, capsys)
    stored = Results.load(out)
    stored.signals["add.y"] = stored["add.y"] + 1e-9  # the stored numbers, edited
    stored.save(out)
    code = main(["rerun", out])
    stdout, err = capsys.readouterr()
    assert code == 1
    assert stdout.splitlines()[-1].startswith("different: ")
    assert "1 of 6 signals differ (first: add.y, max |difference| 1e-09)" in stdout
    assert [n for n in os.listdir(tmp_path) if n.startswith(".rerun-")] == []


def test_rerun_refuses_when_a_file_it_reads_changed(tmp_path, capsys):
    """The diagram edited since the run: nothing runs, one line names the file."""
    out, _ = run(tmp_path, capsys)
    top = tmp_path / "top.yaml"
    top.write_text(top.read_text().replace("sigma: 1.0", "sigma: 2.0"))
    code = main(["rerun", out])
    stdout, err = capsys.readouterr()
    assert code == 2 and stdout == "" and len(err.splitlines()) == 1, err
    assert f"refusing to re-run: {top} has changed since the run" in err


def test_rerun_without_manifest_is_one_line(tmp_path, capsys):
    path = str(tmp_path / "old.npz")
    Results(np.arange(3.0), {"a.y": np.zeros((3, 1))}, {"a.y": None}).save(path)
    assert main(["rerun", path]) == 2
    _, err = capsys.readouterr()
    assert err == f"acsflow: error: {path}: has no manifest (written before acsflow stored one)\n"
    assert main(["rerun", str(tmp_path / "none.npz")]) == 2
    assert capsys.readouterr()[1].endswith("no such result file\n")
