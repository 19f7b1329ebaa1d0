"""Reliability III (issue 26): nothing a user owns is overwritten or lost, a full disk
included; own blocks are probed at check time and named when they raise; imports are
confined; files of another detector or axis are refused; sizes come before work; values
from the command line are named once with their option.

Disk-full cases run twice: on a fault-injected writer (everywhere) and on a real 64 KiB
tmpfs (when the test runs as root and may mount one; skipped otherwise).
"""

from __future__ import annotations

import hashlib
import os
import subprocess

import numpy as np
import pytest
from faults import FullFile, enospc, own_diagram, own_module

from acsflow.cli import main
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.results import Results

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODELS = os.path.join(ROOT, "models")
FDI_AXIS = os.path.join(ROOT, "diagrams", "fdi", "axis.yaml")

SMALL = """\
schema: 1
diagram: small
parameters: {omega0: 25.0, k: 3.0}
blocks:
  c: {type: Constant, params: {value: $omega0}}
  g: {type: Gain, params: {k: $k}}
connections: [c.y -> g.u]
simulation: {dt: 0.01, duration: 20.0}
log: {every: 0.01, signals: [g.y]}
"""

def own_block(folder, name: str, body: str, outputs: str = 'Out("y")') -> str:
    """Write ``name.lower().py`` and a diagram ``name.lower().yaml`` using it."""
    stem = name.lower()
    (folder / f"{stem}.py").write_text(own_module(name, body, outputs))
    (folder / f"{stem}.yaml").write_text(own_diagram(f"{stem}.py", name))
    return str(folder / f"{stem}.yaml")


def digest(path) -> str:
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def one_line(capsys) -> str:
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.fixture
def small(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "d.yaml").write_text(SMALL)
    return tmp_path


RUN = ["--quiet", "--backend", "interpreted"]


# ----- 1. never onto what the run reads ---------------------------------------------------
@pytest.mark.parametrize("option", ["--out", "--rerun", "--checkpoint"])
def test_output_onto_the_diagram_is_refused(small, capsys, option):
    before = digest(small / "d.yaml")
    assert main(["run", "d.yaml", *RUN, option, "d.yaml"]) == 2
    assert one_line(capsys).startswith(f"acsflow: error: {option} d.yaml: is the diagram file")
    assert digest(small / "d.yaml") == before


def test_output_onto_a_subsystem_or_an_imported_module_is_refused(small, capsys):
    top = DiagramBuilder("top")
    top.imports("sneaky.py")
    top.add("s", "d.yaml")
    top.simulation(dt=0.01, duration=1.0)
    top.log("s/g.y")
    top.save(str(small / "top.yaml"))
    (small / "sneaky.py").write_text("BLOCKS = ()\n")
    for target, what in (("d.yaml", "a subsystem file"), ("sneaky.py", "an imported block")):
        before = digest(small / target)
        assert main(["run", "top.yaml", *RUN, "--out", target]) == 2
        line = one_line(capsys)
        assert f"--out {target}: is {what}" in line, line
        assert digest(small / target) == before
        assert not os.path.exists(small / f".{target}.lock")


def test_export_and_plot_refuse_the_result_they_read(small, capsys):
    assert main(["run", "d.yaml", *RUN, "--out", "r.npz"]) == 0
    os.symlink("r.npz", small / "r.csv")  # the same file under an exporter's name
    before = digest(small / "r.npz")
    capsys.readouterr()
    assert main(["export", "r.npz", "--out", "r.csv"]) == 2
    assert "--out r.csv: is the result file this command reads" in one_line(capsys)
    assert digest(small / "r.npz") == before
    assert main(["export", "r.npz", "--out", "/etc/hostname/x.csv"]) == 2
    assert one_line(capsys) == ("acsflow: error: --out /etc/hostname/x.csv: /etc/hostname is "
                                "a file, not a folder")
    assert main(["plot", "r.npz", "g.y", "--out", "/proc/x.png"]) == 2
    assert one_line(capsys).startswith("acsflow: error: --out /proc/x.png: cannot write there")


@pytest.mark.parametrize("body", [b"hello\n", bytes(range(256)) * 8])
@pytest.mark.parametrize("command", [["info"], ["plot", "g.y"], ["export", "--out", "x.csv"]])
def test_result_commands_read_safely(small, capsys, body, command):
    (small / "bad.npz").write_bytes(body)
    argv = [command[0], "bad.npz", *command[1:]]
    assert main(argv) == 2
    line = one_line(capsys)
    assert line == "acsflow: error: bad.npz: not a result file (not an .npz file (not a zip " \
                   "archive))", line


# ----- 2. a full disk: fault-injected writers -------------------------------------------
def test_recording_write_failure_leaves_nothing_under_its_name(small, capsys, monkeypatch):
    from acsflow.runtime.streaming import RerunSink

    class Full:  # the recording's file on a full disk
        def __init__(self, fh):
            self.close = fh.close

        write = flush = fileno = staticmethod(enospc)

    original = RerunSink.__init__

    def init(self, *args, **kwargs):
        original(self, *args, **kwargs)
        self.fh = Full(self.fh)

    monkeypatch.setattr(RerunSink, "__init__", init)
    code = main(["run", "d.yaml", *RUN, "--rerun", "r.rrd", "--out", "r.npz"])
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0] == ("acsflow: error: cannot write --rerun r.rrd (No space left on device); "
                      "no recording was kept (nothing was left under that name)")
    assert sorted(os.listdir(small)) == ["d.yaml", "r.npz"]  # no temporary, no lock
    np.testing.assert_array_equal(Results.load("r.npz")["g.y"][:, 0], 75.0)


def test_checkpoint_write_failure_does_not_stop_the_run(small, capsys, monkeypatch):
    import acsflow.runtime.checkpoint as checkpoint

    monkeypatch.setattr(checkpoint, "atomic_write", enospc)
    code = main(["run", "d.yaml", *RUN, "--out", "r.npz", "--checkpoint", "r.ckpt",
                 "--checkpoint-every", "0"])
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("acsflow: error: cannot write --checkpoint r.ckpt (No space left "
                             "on device)")
    assert Results.load("r.npz")["g.y"].shape == (2001, 1)


def test_results_with_nowhere_to_go_say_how_much_they_need(small, capsys, monkeypatch):
    monkeypatch.setattr(Results, "save", lambda self, path: enospc())
    assert main(["run", "d.yaml", *RUN, "--out", "r.npz"]) == 2
    line = one_line(capsys)
    assert line.startswith("acsflow: error: cannot write r.npz (No space left on device) nor "
                           "a fallback file"), line
    assert line.endswith("they need about 0.032 MB: free some space and run again"), line
    assert sorted(os.listdir(small)) == ["d.yaml"]


def test_lock_on_a_full_disk_or_a_folder_is_one_line_and_leaves_nothing(small, capsys,
                                                                       monkeypatch):
    import acsflow.runtime.outputs as outputs

    monkeypatch.setattr(outputs, "open", FullFile, raising=False)
    assert main(["run", "d.yaml", *RUN, "--out", "r.npz"]) == 2
    assert one_line(capsys) == ("acsflow: error: --out r.npz: cannot write there (No space "
                                "left on device)")
    assert sorted(os.listdir(small)) == ["d.yaml"]
    monkeypatch.setattr(outputs, "open", open, raising=False)
    os.mkdir(small / ".q.npz.lock")
    assert main(["run", "d.yaml", *RUN, "--out", "q.npz"]) == 2
    assert "cannot hold the lock file" in one_line(capsys)


# ----- 2. a full disk: a real 64 KiB tmpfs -----------------------------------------------
@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny"
    path.mkdir()
    if os.geteuid() != 0 or subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(path)],
            capture_output=True).returncode != 0:
        pytest.skip("needs root to mount a 64 KiB tmpfs")
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], capture_output=True)


def test_a_real_full_disk_keeps_results_and_leaves_no_truncated_file(small, tiny, capsys):
    long = ["--duration", "400"]  # 40,001 samples: 320 kB, more than the tmpfs holds
    code = main(["run", "d.yaml", *RUN, *long, "--rerun", str(tiny / "r.rrd"),
                 "--out", str(tiny / "r.npz"), "--checkpoint", str(tiny / "r.ckpt")])
    err = capsys.readouterr().err.splitlines()
    assert code == 2, err
    assert os.listdir(tiny) == []  # nothing truncated under the user's names, no lock
    assert any(f"cannot write --rerun {tiny}/r.rrd (No space left on device)" in e
               for e in err), err
    kept = [e for e in err if "the results are kept in" in e]
    assert len(kept) == 1, err
    path = kept[0].rsplit(" ", 1)[1]
    assert os.path.dirname(path) == str(small)
    np.testing.assert_array_equal(Results.load(path)["g.y"][:, 0], 75.0)
    (tiny / "fill").write_bytes(b"\0" * 60_000)  # now the disk is full
    with open(tiny / "fill", "ab") as fh:
        try:
            fh.write(b"\0" * 65536)
        except OSError:
            pass
    assert main(["run", "d.yaml", *RUN, "--out", str(tiny / "r.npz")]) == 2
    assert one_line(capsys) == (f"acsflow: error: --out {tiny}/r.npz: cannot write there "
                                "(No space left on device)")
    assert os.listdir(tiny) == ["fill"]


# ----- 3. blocks of one's own -------------------------------------------------------------
@pytest.mark.parametrize("name, body, outputs, says", [
    ("Three", "return (u.u, 2.0 * u.u, 3.0)", 'Out("y")',
     "output returned 3 value(s) for 1 output port(s)"),
    ("Nothing", "y = u.u", 'Out("y")',
     "output returned None (no return?), not a tuple of 1 value(s)"),
    ("Wide", "import numpy as np\nreturn (np.zeros(3) + u.u,)", 'Out("y")',
     "output 'y' has shape (3,), declared ()"),
    ("Sneaky", "return (p.k * u.u,)", 'Out("y", depends_on=())',
     "output 'y' reads input 'u', which its depends_on leaves out"),
    ("Typo", "return (u.v,)", 'Out("y")', "raised AttributeError at typo.py:14 when called"),
])
def test_own_block_probe_is_one_line_naming_block_type_module_and_line(
        tmp_path, capsys, name, body, outputs, says):
    path = own_block(tmp_path, name, body, outputs)
    assert main(["check", path]) == 2
    line = one_line(capsys)
    assert line.startswith(f"acsflow: error: {path}:6: blocks.mine: block mine ({name}, "
                           f"{name.lower()}.py:13): "), line
    assert says in line, line


def test_own_block_that_is_right_passes_the_probe(tmp_path, capsys):
    path = own_block(tmp_path, "Fine", "return (p.k * u.u,)")
    assert main(["check", path]) == 0
    out = capsys.readouterr().out
    assert f"imported block modules (their code ran): {tmp_path}/fine.py" in out


def test_a_raise_at_run_time_names_block_module_line_and_t_and_keeps_the_partial_file(
        tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = own_block(tmp_path, "Raising", """\
        if t > 3.0:
            raise ValueError(f"user kernel failed at t={t}")
        return (p.k * u.u,)""")
    assert main(["run", path, "--quiet", "--backend", "interpreted", "--out", "r.npz"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == ["partial results up to the failure written to r.partial.npz",
                   "acsflow: error: block mine (Raising, raising.py:15) raised ValueError at "
                   "t = 3.005 s: user kernel failed at t=3.005"], err
    partial = Results.load("r.partial.npz")
    assert partial.meta["partial"] == "kernel error" and not os.path.exists("r.npz")
    np.testing.assert_array_equal(partial.time, np.arange(7) * 0.5)  # 0 ... 3 s kept
    np.testing.assert_array_equal(partial["mine.y"][:, 0], 2.0)


def test_a_raise_inside_the_compiled_loop_keeps_the_partial_file(tmp_path, capsys,
                                                                monkeypatch):
    """numba runs the kernel: no Python frame names the block; the results are kept."""
    monkeypatch.chdir(tmp_path)
    path = own_block(tmp_path, "Raising", """\
        if t > 3.0:
            raise ValueError("user kernel failed")
        return (p.k * u.u,)""")
    assert main(["run", path, "--quiet", "--backend", "compiled", "--out", "r.npz"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[-1].startswith("acsflow: error: ") and "user kernel failed" in err[-1], err
    assert "raising.py:15" in err[-1] or "the run stopped between t = 0 and 5 s" in err[-1]
    assert Results.load("r.partial.npz").meta["partial"] == "kernel error"


# ----- 4. imports: code execution, explicitly ----------------------------------------------
def test_imports_outside_the_folder_need_allow_imports(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    marker = tmp_path / "RAN"
    (tmp_path / "evil.py").write_text(f"open({str(marker)!r}, 'w').close()\nBLOCKS = ()\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "e.yaml").write_text(SMALL.replace(
        "diagram: small", "diagram: e\nimports: [../evil.py]"))
    for command in (["check"], ["graph", "--out", "e.png"], ["run", "--quiet"]):
        assert main([command[0], "sub/e.yaml", *command[1:]]) == 2
        line = one_line(capsys)
        assert line.startswith("acsflow: error: sub/e.yaml:3: imports[0]: ../evil.py: "
                               f"{tmp_path}/evil.py is outside the diagram's folder"), line
        assert "give --allow-imports" in line and not marker.exists()
    assert main(["check", "sub/e.yaml", "--allow-imports"]) == 0
    assert marker.exists()
    assert f"imported block modules (their code ran): {tmp_path}/evil.py" in \
        capsys.readouterr().out


@pytest.mark.parametrize("imports, says", [
    ("5", "imports: must be a list of .py files or module names"),
    ("[../../../../../../../../etc/passwd]", "/etc/passwd is outside the diagram's folder"),
    ("[d.yaml]", "d.yaml: not a Python file"),
])
def test_bad_imports_are_one_plain_line(small, capsys, imports, says):
    (small / "x.yaml").write_text(SMALL.replace("diagram: small", f"imports: {imports}")
                                  .replace("type: Gain", "type: Leak"))
    assert main(["check", "x.yaml"]) == 2
    line = one_line(capsys)  # no follow-up "unknown block type 'Leak'"
    assert line.startswith("acsflow: error: x.yaml:2: imports") and says in line, line


def test_rerun_checks_every_hash_it_re_reads(tmp_path, capsys, monkeypatch):
    import json

    monkeypatch.chdir(tmp_path)
    path = own_block(tmp_path, "Fine", "return (p.k * u.u,)")
    assert main(["run", path, *RUN, "--out", "r.npz"]) == 0
    assert main(["rerun", "r.npz"]) == 0
    with open(tmp_path / "fine.py", "a") as fh:
        fh.write("# edited\n")
    capsys.readouterr()
    assert main(["rerun", "r.npz"]) == 2
    assert one_line(capsys) == (f"acsflow: error: r.npz: refusing to re-run: {tmp_path}/fine.py "
                                "has changed since the run (sha256 differs from the manifest's)")
    # a result file pointing at another diagram than the one it hashed
    (tmp_path / "other.yaml").write_text(SMALL)
    with np.load("r.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["_manifest"]))
    meta["meta"]["manifest"]["diagram"]["path"] = str(tmp_path / "other.yaml")
    arrays["_manifest"] = np.array(json.dumps(meta))
    np.savez("r.npz", **arrays)
    assert main(["rerun", "r.npz"]) == 2
    assert "is not among the files it hashed" in one_line(capsys)


# ----- 5. files know what they are ------------------------------------------------------
@pytest.mark.parametrize("sets, says", [
    (["curves=yaw_linear_thresholds.npz"], "holds curves for the linear detector on yaw axis, "
                                           "but this slot's detector is atdnn"),
    (["curves=roll_thresholds.npz"], "made with another model than this slot's"),
    (["model=roll.npz"], "made with another model than this slot's"),
    (["curves=yaw.npz"], "not a threshold file (it has no _manifest array"),
])
def test_files_of_another_detector_or_axis_are_one_line_at_load(capsys, sets, says):
    argv = [a for s in sets for a in ("--set", s.replace("=", f"={MODELS}/"))]
    assert main(["check", FDI_AXIS, *argv]) == 2
    line = one_line(capsys)
    assert says in line and "decision.yaml:31" in line, line


def test_committed_files_record_what_their_names_say():
    from acsflow.fdi.observers.identity import from_name, identity, sha256

    for name in sorted(os.listdir(MODELS)):
        if not name.endswith(".npz"):
            continue
        path = os.path.join(MODELS, name)
        want, got = from_name(path), identity(path)
        model = want.pop("model", None)
        assert {k: got.get(k) for k in want} == want, name
        if name.endswith("_thresholds.npz"):
            assert got["model_sha256"] == (sha256(model) if model else ""), name


def test_stamping_changes_the_manifest_only(tmp_path):
    from acsflow.fdi.decision.thresholds import Thresholds
    from acsflow.fdi.observers.identity import identity, stamp

    src = os.path.join(MODELS, "yaw_thresholds.npz")
    copy = str(tmp_path / "c.npz")
    with open(src, "rb") as a, open(copy, "wb") as b:
        b.write(a.read())
    assert stamp(copy, {"axis": "roll"}) and not stamp(copy, {"axis": "roll"})
    assert identity(copy)["axis"] == "roll"
    old, new = Thresholds.load(src), Thresholds.load(copy)
    for key in ("times_min", "mean", "std"):
        np.testing.assert_array_equal(getattr(old, key), getattr(new, key))
    assert (old.alpha_upper, old.window, old.axis, new.axis) == (5.0, 250, "yaw", "roll")


# ----- 7, 8, 10: sizes, command-line values, file names ----------------------------------
def test_a_sweep_beyond_memory_is_refused_before_work(small, capsys):
    values = ",".join(str(20 + i) for i in range(1000))
    assert main(["run", "d.yaml", *RUN, "--grid", f"omega0={values}", "--grid",
                 f"k={values}"]) == 2
    line = one_line(capsys)
    assert line.startswith("acsflow: error: omega0 x k: 1,000,000 scenarios need about "), line
    assert "(logs 16 GB," in line and line.endswith("(or --yes to try anyway)"), line


def test_size_estimate_is_the_logs_closed_form():
    import tempfile

    from acsflow.registry import REGISTRY
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram
    from acsflow.runtime.sizes import estimate, refusal

    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as fh:
        fh.write(SMALL)
    try:
        plan = resolve(load_diagram(fh.name, REGISTRY))
    finally:
        os.unlink(fh.name)
    assert estimate(plan, 10)["logs"] == 2001 * 10 * 8  # one scalar signal, every step
    assert refusal(plan, 10, "k", available=10**9) is None
    assert refusal(plan, 10, "k", available=1000).startswith("k: 10 scenarios need about")


@pytest.mark.parametrize("argv, origin", [
    (["--set", "omega0=250 furlongs"], "(value from --set omega0)"),
    (["--set", "omega0=5 V"], "(value from --set omega0)"),
    (["--batch", "omega0=20,5 V,30"], "(value from --batch omega0, item 2 of 3)"),
    (["--grid", "omega0=20,5 V", "--grid", "setpoint_deg=2,3"],
     "(value from --grid omega0, item 2 of 2)"),
])
def test_a_bad_command_line_value_is_one_line_naming_its_option(capsys, argv, origin):
    assert main(["check", os.path.join(ROOT, "diagrams", "axis.yaml"), *argv]) == 2
    line = one_line(capsys)
    assert "is not in its unit rad/s" in line and line.endswith(origin), line


def test_fdi_case_on_a_missing_file_says_so(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["fdi", "case", "missing.yaml"]) == 2
    assert one_line(capsys) == "acsflow: error: missing.yaml: no such scenario file"


def test_fdi_case_refuses_curves_of_another_detector_before_running(capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert main(["fdi", "case", "F1", "--detector", "linear", "--curves",
                 "models/{axis}_thresholds.npz", "--out", "out/never"]) == 2
    assert one_line(capsys).endswith("roll_thresholds.npz holds curves for the atdnn detector "
                                     "on roll axis, but this slot's detector is linear")


def test_rerun_of_a_run_that_allowed_imports_allows_them_again(tmp_path, capsys,
                                                                monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "fine.py").write_text(own_module("Fine", "return (p.k * u.u,)"))
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "d.yaml").write_text(own_diagram("../lib/fine.py", "Fine"))
    assert main(["run", "sub/d.yaml", *RUN, "--out", "r.npz"]) == 2
    assert "give --allow-imports" in one_line(capsys)
    assert main(["run", "sub/d.yaml", *RUN, "--allow-imports", "--out", "r.npz"]) == 0
    assert main(["rerun", "r.npz"]) == 0
    assert "bit-identical" in capsys.readouterr().out
