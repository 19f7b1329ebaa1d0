"""The command line: check, run (--set, --batch), blocks, graph; one-line errors, exit 2."""

from __future__ import annotations

import glob
import os
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from acsflow.cli import main
from acsflow.fdi.registry import REGISTRY
from acsflow.runtime.results import Results

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENARIOS = os.path.join(ROOT, "diagrams", "scenarios")  # scenario files, not diagrams
DIAGRAMS = sorted(p for p in glob.glob(os.path.join(ROOT, "diagrams", "**", "*.yaml"),
                                       recursive=True) if not p.startswith(SCENARIOS))


def write(folder, name: str, text: str) -> str:
    path = os.path.join(str(folder), name)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(textwrap.dedent(text).lstrip("\n"))
    return path


def cli(capsys, *argv) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


GOOD = """
schema: 1
diagram: small
parameters:
  k: 2.0
blocks:
  clock: {type: Clock}
  g: {type: Gain, params: {k: $k}}
  lag: {type: FirstOrderLag, params: {tau_s: 0.1}}
connections:
  - clock.y -> g.u
  - g.y -> lag.u
simulation: {dt: 0.01, duration: 0.2}
log: {signals: [g.y, lag.y]}
"""


# ----- check --------------------------------------------------------------------------
def test_diagrams_folder_has_the_thesis_diagrams():
    names = {os.path.basename(p) for p in DIAGRAMS}
    assert {"axis.yaml", "wheel.yaml"} <= names


@pytest.mark.parametrize("path", DIAGRAMS, ids=os.path.basename)
def test_check_passes_on_every_diagram(path, capsys):
    """Subsystem files too: run alone, their inports are driven by their ``value``s."""
    code, out, err = cli(capsys, "check", path)
    assert (code, err) == (0, "")
    assert out.strip().endswith(f"ok: {path}")


def test_check_prints_execution_order(tmp_path, capsys):
    code, out, _ = cli(capsys, "check", write(tmp_path, "d.yaml", GOOD))
    assert code == 0
    lines = out.splitlines()
    assert lines[0].startswith("small: 3 blocks, dt = 0.01 s, 20 steps, batch 1")
    order = [line.split()[1] for line in lines[1:4]]
    assert order == ["clock", "g", "lag"]


# ----- bad diagrams: exit 2, one line naming file:line --------------------------------
BAD = {
    "unknown_type": (GOOD.replace("type: Gain,", "type: Gian,"),
                     r"d\.yaml:7: blocks\.g\.type: unknown block type 'Gian' "
                     r"\(did you mean 'Gain'\?\)"),
    "unconnected": (GOOD.replace("  - g.y -> lag.u\n", ""),
                    r"d\.yaml:8: blocks\.lag: input lag\.u is not connected"),
    "unit_mismatch": (GOOD.replace("lag: {type: FirstOrderLag, params: {tau_s: 0.1}}",
                                   "lag: {type: MotorDisturbances}\n  body: {type: Body1Axis}")
                          .replace("  - g.y -> lag.u\n",
                                   "  - g.y -> lag.tau_m\n  - body.rate -> lag.theta\n"
                                   "  - body.rate -> lag.omega\n  - g.y -> body.torque\n"
                                   "  - g.y -> body.disturbance\n")
                          .replace("log: {signals: [g.y, lag.y]}", "")
                          .replace("  k: 2.0\n", "  k: 2.0 N*m/s\n"),  # g.y in N*m
                      r"d\.yaml:13: connections\[2\]: unit mismatch: body\.rate is in rad/s, "
                      r"lag\.theta expects rad"),
    "algebraic_loop": (GOOD.replace("clock: {type: Clock}",
                                    "clock: {type: Clock}\n  add: {type: Sum}")
                           .replace("  - clock.y -> g.u\n",
                                    "  - clock.y -> add.a\n  - g.y -> add.b\n"
                                    "  - add.y -> g.u\n"),
                       r"d\.yaml:1[123]: connections\[[012]\]: algebraic loop: "
                       r"add\.y -> g\.u -> g\.y -> add\.b -> add\.y \("),
}


@pytest.mark.parametrize("case", sorted(BAD))
@pytest.mark.parametrize("command", ["check", "run", "graph"])
def test_bad_diagram_one_line_exit_2(case, command, tmp_path, capsys):
    text, pattern = BAD[case]
    path = write(tmp_path, "d.yaml", text)
    extra = ["--out", str(tmp_path / "x.png")] if command == "graph" else []
    code, out, err = cli(capsys, command, path, *extra)
    assert code == 2
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"acsflow: error: {path}:")
    assert re.search(pattern, lines[0]), lines[0]
    assert not (tmp_path / "x.png").exists()


NO_TRACEBACK = {
    "missing file": ["check", "does/not/exist.yaml"],
    "python tag": ["check", "{tag}"],
    "binary file": ["check", "{binary}"],
    "bad --set": ["run", "{good}", "--set", "k"],
    "unknown --set": ["run", "{good}", "--set", "kk=3"],
    "bad --batch lengths": ["run", "{good}", "--batch", "k=1,2", "--batch", "seed=1,2,3"],
    "unknown block": ["blocks", "Gian"],
    "nonfinite": ["run", "{good}", "--quiet", "--set", "lag.tau_s=1e-300"],
}


def bad_inputs(tmp_path) -> dict[str, str]:
    tag = write(tmp_path, "tag.yaml",
                GOOD.replace("{k: $k}", "{k: !!python/object/apply:os.getpid []}"))
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\xff\xfe\x00\x01binary")
    return {"tag": tag, "binary": str(binary), "good": write(tmp_path, "good.yaml", GOOD)}


@pytest.mark.parametrize("case", sorted(NO_TRACEBACK))
def test_bad_input_never_a_traceback_in_process(case, tmp_path, capsys):
    argv = [a.format(**bad_inputs(tmp_path)) for a in NO_TRACEBACK[case]]
    code, _, err = cli(capsys, *argv)
    assert code == 2
    assert "Traceback" not in err
    assert err.splitlines()[-1].startswith("acsflow: error: ")
    assert all(line.startswith("acsflow: error: ") or "partial results" in line
               for line in err.splitlines())


def test_bad_input_never_a_traceback_subprocess(tmp_path):
    files = bad_inputs(tmp_path)
    env = {k: v for k, v in os.environ.items() if k != "ACSFLOW_DEBUG"}
    for case in ("python tag", "unknown --set", "nonfinite"):
        argv = [a.format(**files) for a in NO_TRACEBACK[case]]
        proc = subprocess.run([sys.executable, "-m", "acsflow", *argv], capture_output=True,
                              text=True, env=env, timeout=120)
        assert proc.returncode == 2, (case, proc.stderr)
        assert "Traceback" not in proc.stderr
        assert len(proc.stderr.splitlines()) == 1, (case, proc.stderr)
        assert proc.stderr.startswith("acsflow: error: ")


def test_python_tag_is_not_executed(tmp_path, capsys):
    marker = tmp_path / "ran"
    path = write(tmp_path, "d.yaml", GOOD.replace(
        "{k: $k}", f"{{k: !!python/object/apply:os.system ['touch {marker}']}}"))
    code, _, err = cli(capsys, "run", path, "--quiet")
    assert code == 2 and "d.yaml:7" in err
    assert not marker.exists()


# ----- blocks -------------------------------------------------------------------------
def test_blocks_lists_every_registered_type(capsys):
    code, out, err = cli(capsys, "blocks")
    assert (code, err) == (0, "")
    listed = {line.split(":")[0] for line in out.splitlines() if not line.startswith(" ")}
    assert listed == set(REGISTRY)


def test_blocks_one_type(capsys):
    code, out, _ = cli(capsys, "blocks", "FirstOrderLag")
    assert code == 0
    assert out.startswith("FirstOrderLag: ")
    assert re.search(r"param tau_s\s+= 1\.0\s+\[s\] > 0", out)


def test_blocks_unknown_type_suggests(capsys):
    code, out, err = cli(capsys, "blocks", "Gian")
    assert code == 2 and out == ""
    assert err == "acsflow: error: unknown block type 'Gian' (did you mean 'Gain'?)\n"


# ----- graph --------------------------------------------------------------------------
def test_graph_writes_png(tmp_path, capsys):
    png = tmp_path / "g.png"
    code, out, err = cli(capsys, "graph", write(tmp_path, "d.yaml", GOOD), "--out", str(png))
    assert code == 0 and f"wrote {png}" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 1000


# ----- run: --set and --batch ---------------------------------------------------------
def test_run_writes_results(tmp_path, capsys):
    out = tmp_path / "r.npz"
    code, stdout, err = cli(capsys, "run", write(tmp_path, "d.yaml", GOOD), "--quiet",
                            "--out", str(out))
    assert (code, err) == (0, "")
    assert stdout.startswith("done: small, 21 samples x 1 scenario(s)")
    r = Results.load(str(out))
    np.testing.assert_allclose(r["g.y"][:, 0], 2.0 * r.time, rtol=0, atol=1e-15)


def test_run_set_overrides(tmp_path, capsys):
    out = tmp_path / "r.npz"
    code, _, err = cli(capsys, "run", write(tmp_path, "d.yaml", GOOD), "--quiet",
                       "--out", str(out), "--set", "k=-4", "--set", "simulation.dt=0.02",
                       "--duration", "0.1")
    assert (code, err) == (0, "")
    r = Results.load(str(out))
    np.testing.assert_allclose(r.time, [0.0, 0.02, 0.04, 0.06, 0.08, 0.1], atol=1e-15)
    np.testing.assert_allclose(r["g.y"][:, 0], -4.0 * r.time, rtol=0, atol=1e-15)


def test_run_batch(tmp_path, capsys):
    out = tmp_path / "r.npz"
    code, stdout, err = cli(capsys, "run", write(tmp_path, "d.yaml", GOOD), "--quiet",
                            "--out", str(out), "--batch", "g.k=1,3", "--batch", "seed=7,8",
                            "--set", "lag.tau_s=0.5")
    assert (code, err) == (0, "")
    assert "21 samples x 2 scenario(s)" in stdout
    r = Results.load(str(out))
    assert r["g.y"].shape == (21, 2)
    np.testing.assert_allclose(r["g.y"], np.outer(r.time, [1.0, 3.0]), rtol=0, atol=1e-15)
    assert r.meta["seeds"] == [7, 8]


def test_run_on_nonfinite_mark(tmp_path, capsys):
    out = tmp_path / "r.npz"
    code, _, err = cli(capsys, "run", write(tmp_path, "d.yaml", GOOD), "--quiet",
                       "--out", str(out), "--batch", "lag.tau_s=0.1,1e-300",
                       "--on-nonfinite", "mark")
    assert code == 0
    assert err.startswith("scenario failed: non-finite value in ")
    assert "scenario 1" in err and len(err.splitlines()) == 1
    r = Results.load(str(out))
    assert r.meta["failed_scenarios"] == [1]
    assert len(r.time) == 21 and np.isfinite(r["lag.y"][:, 0]).all()
