"""Blocks of one's own: ``imports:`` in a diagram file and ``--blocks`` on the CLI; the
registry contract (a module-level BLOCKS tuple); one-line errors for a bad module."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from acsflow.cli import main
from acsflow.fdi.registry import REGISTRY as FDI_REGISTRY
from acsflow.registry import REGISTRY
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.results import Results

LOWPASS = '''
"""A block of one's own, outside the package."""
from acsflow.blocks import Block, In, Out, Param, Rate, StateVar


class LowPass(Block):
    """First-order low-pass.  dx/dt = (u - x)/tau_s,  y = x"""
    inputs = (In("u"),)
    outputs = (Out("y", unit="like:u", depends_on=()),)
    params = (Param("tau_s", 1.0, unit="s", low=0.0, low_open=True),)
    states = (StateVar("x"),)
    rate = Rate.continuous()

    @staticmethod
    def output(t, x, u, p):
        return (x[0],)

    @staticmethod
    def derivative(t, x, u, p):
        return ((u.u - x[0]) / p.tau_s,)


BLOCKS = (LowPass,)
'''


def diagram(*imports: str) -> str:
    """A constant 1 into LowPass (tau 2 s) for 10 s, importing ``imports``: the file text
    (imports on line 3)."""
    b = DiagramBuilder("step")
    b.imports(*imports)
    b.add("src", "Constant", params={"value": 1.0})
    b.add("lp", "LowPass", params={"tau_s": 2.0})
    b.connect("src.y", "lp.u")
    b.simulation(dt=0.01, duration=10.0)
    b.log("lp.y", every=1.0)
    return b.to_yaml()


@pytest.fixture
def own(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "my_blocks.py").write_text(LOWPASS)
    return tmp_path


def test_one_registry_has_the_fdi_blocks():
    assert REGISTRY == FDI_REGISTRY
    assert {"ATDNNObserver", "TrimReference", "Gain", "Rotor"} <= set(REGISTRY)


def test_diagram_imports_a_block_file_and_runs_from_the_cli(own):
    """A fresh process: the diagram names the module by a path relative to itself."""
    (own / "step.yaml").write_text(diagram("mine/my_blocks.py"))
    out = own / "r.npz"
    proc = subprocess.run([sys.executable, "-m", "acsflow", "run", "step.yaml", "--quiet",
                           "--backend", "interpreted", "--out", str(out)],
                          cwd=own / "mine", capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "no such diagram file" in proc.stderr  # cwd is mine/
    proc = subprocess.run([sys.executable, "-m", "acsflow", "run", "../step.yaml", "--quiet",
                           "--backend", "interpreted", "--out", str(out)],
                          cwd=own / "mine", capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    r = Results.load(str(out))
    # RK4 at dt = 0.01 s against the closed form 1 - exp(-t/tau)
    np.testing.assert_allclose(r["lp.y"][:, 0], 1 - np.exp(-r.time / 2.0), atol=1e-9)


def test_blocks_option_takes_a_module_name(own, capsys, monkeypatch):
    monkeypatch.syspath_prepend(str(own / "mine"))
    (own / "step.yaml").write_text(diagram())
    code = main(["run", str(own / "step.yaml"), "--quiet", "--blocks", "my_blocks",
                 "--out", str(own / "r.npz")])
    assert code == 0, capsys.readouterr().err
    assert main(["rerun", str(own / "r.npz")]) == 0  # the manifest names the module
    assert main(["blocks", "LowPass", "--blocks", "my_blocks"]) == 0
    page = capsys.readouterr().out
    assert "param tau_s" in page and "my_blocks.py" in page
    assert main(["check", str(own / "step.yaml")]) == 2  # without the module: unknown type
    assert "unknown block type 'LowPass'" in capsys.readouterr().err


@pytest.mark.parametrize("text, message", [
    ("BLOCKS = (1,)\n", "bad.py: BLOCKS[0] is not a Block class (1)"),
    ("x = 1\n", "bad.py: has no BLOCKS"),
    ("x = 1\ndef f(:\n", "bad.py: SyntaxError while importing (bad.py:2)"),
    ("import math\nraise RuntimeError('boom')\n", "bad.py: RuntimeError while importing "
                                                   "(bad.py:2): boom"),
    (None, "bad.py: no such file"),
])
def test_a_bad_module_is_one_line_naming_file_line_key(own, capsys, text, message):
    if text is not None:
        (own / "bad.py").write_text(text)
    path = own / "step.yaml"
    path.write_text(diagram("mine/my_blocks.py", "bad.py"))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err  # no follow-up 'unknown block type'
    assert err.startswith(f"acsflow: error: {path}:3: imports[1]: {message}")


def test_blocks_option_error_names_the_option(own, capsys):
    (own / "bad.py").write_text("BLOCKS = 3\n")
    assert main(["blocks", "--blocks", str(own / "bad.py")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("acsflow: error: --blocks ") and "BLOCKS must be a tuple" in err


def test_a_module_may_not_take_a_library_name(own, capsys):
    (own / "clash.py").write_text("from acsflow.blocks.math import Gain as G\n"
                                  "class Gain(G):\n    pass\nBLOCKS = (Gain,)\n")
    assert main(["blocks", "--blocks", str(own / "clash.py")]) == 2
    assert "block type Gain is already registered" in capsys.readouterr().err


def test_blocks_name_prints_the_whole_docstring(capsys):
    """The page of one block carries every [R] flag of its docstring."""
    from acsflow.blocks.wheel import EMFTorqueLimiting

    assert main(["blocks", "EMFTorqueLimiting"]) == 0
    page = capsys.readouterr().out
    doc = EMFTorqueLimiting.__doc__
    assert doc.count("[R]") >= 1 and page.count("[R]") == doc.count("[R]")
    assert "param " in page and "in   " in page


def lowpass_clock() -> DiagramBuilder:
    """A clock into LowPass (lowpass.py beside the diagram), 0.6 s."""
    b = DiagramBuilder("tiered")
    b.imports("lowpass.py")
    b.add("clock", "Clock")
    b.add("lp", "LowPass", params={"tau_s": 0.5})
    b.connect("clock.y", "lp.u")
    b.simulation(dt=0.01, duration=0.6, integrator="rk4")
    b.log("lp.y")
    return b


class _UntilBuilt:
    """A sink that holds the run at its first write until the background build is done."""

    def __init__(self, plan):
        self.plan = plan

    def write(self, results, filled):
        import time

        from acsflow.runtime import build

        while not build.cached(self.plan) and build._builder(build.paths(self.plan)[1]):
            time.sleep(0.1)

    def close(self, results):
        pass


def test_own_block_compiles_in_the_background_and_the_run_switches(tmp_path, monkeypatch):
    """A block module of one's own (``imports:``, beside the diagram) is imported by path in
    the background build's process, so the run leaves Python for the compiled loop as with
    the library's blocks (before, that process could not import it and the run stayed in
    Python); the switched run equals the interpreter's."""
    pytest.importorskip("numba")
    from acsflow.runtime.compiled import simulate_compiled
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram
    from acsflow.runtime.scheduler import RunOptions, simulate

    monkeypatch.setenv("ACSFLOW_CACHE", str(tmp_path / "cache"))  # cold
    (tmp_path / "lowpass.py").write_text(textwrap.dedent(LOWPASS).lstrip())
    lowpass_clock().save(str(tmp_path / "d.yaml"))
    plan = resolve(load_diagram(str(tmp_path / "d.yaml"), dict(REGISTRY)))
    assert plan.node("lp").block.__module__.startswith("acsflow_blocks_lowpass_")
    tiered = simulate_compiled(plan, [_UntilBuilt(plan)], RunOptions(chunk_steps=10),
                               tier="tiered")
    assert tiered.meta["engine"] == "python, then compiled from t = 0.1 s", tiered.meta
    np.testing.assert_array_equal(tiered["lp.y"], simulate(plan)["lp.y"])
