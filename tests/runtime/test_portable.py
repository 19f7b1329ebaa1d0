"""Portable diagrams (runtime/loader.py find_file): a diagram copied anywhere finds the
library's subsystems and data files; a missing one says where it looked."""

from __future__ import annotations

import os
import shutil

from acsflow.cli import main
from acsflow.runtime.labelled import Result

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_a_copied_diagram_checks_and_runs_from_its_new_folder(tmp_path, capsys, monkeypatch):
    shutil.copy(os.path.join(ROOT, "diagrams", "axis.yaml"), tmp_path / "my_axis.yaml")
    shutil.copy(os.path.join(ROOT, "diagrams", "fdi", "axis.yaml"), tmp_path / "my_fdi.yaml")
    monkeypatch.chdir(tmp_path)  # nothing of the package in the working folder either
    assert main(["check", "my_axis.yaml"]) == 0
    assert main(["check", "my_fdi.yaml"]) == 0  # ../axis.yaml, detectors/, ../../models/
    capsys.readouterr()
    assert main(["run", "my_axis.yaml", "--duration", "12", "--backend", "interpreted",
                 "--quiet", "--out", "a.npz"]) == 0
    a = Result.load("a.npz")
    assert a.units["wheel.speed"] == "rad/s" and a["wheel.speed"].shape == (3, 1)
    # the same run from the library's own file gives the same numbers
    assert main(["run", os.path.join(ROOT, "diagrams", "axis.yaml"), "--duration", "12",
                 "--backend", "interpreted", "--quiet", "--out", "b.npz"]) == 0
    assert (Result.load("b.npz")["body.angle"] == a["body.angle"]).all()


def test_a_missing_subsystem_says_where_it_looked(tmp_path, capsys):
    text = open(os.path.join(ROOT, "diagrams", "axis.yaml")).read()
    path = tmp_path / "d.yaml"
    path.write_text(text.replace("type: wheel.yaml", "type: whel.yaml"))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    library = os.path.join(ROOT, "diagrams")
    assert err.endswith(f"blocks.wheel.type: subsystem file not found: "
                        f"{tmp_path}/whel.yaml, nor whel.yaml in {library}/ or a folder under "
                        "it")
    assert len(err.splitlines()) == 1
