"""Looking at results: plot --overlay and a time window, the per-scenario table
(info --scenarios) and step metrics (step-info, Result.step_info) against python-control."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from acsflow.cli import main
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.labelled import Result


def step() -> DiagramBuilder:
    """A unit step into a second-order system (wn = 2 rad/s, zeta = 0.2) and its error."""
    b = DiagramBuilder("step")
    b.parameter("wn", 2.0)
    b.parameter("zeta", 0.2)
    b.add("u", "Step", params={"step_time_s": 0.0, "initial": 0.0, "final": 1.0})
    b.add("g", "TransferFunction", params={"num": [4.0], "den": [1.0, 0.8, 4.0]})
    b.add("err", "Sum", params={"sign_b": -1.0})
    b.connect("u.y", "g.u")
    b.connect("g.y", "err.a")
    b.connect("u.y", "err.b")
    b.simulation(dt=0.01, duration=20.0, integrator="rk4")
    b.log("g.y", "u.y", "err.y")
    return b


@pytest.fixture
def step_result(tmp_path, capsys):
    d = tmp_path / "d.yaml"
    step().save(str(d))
    out = tmp_path / "r.npz"
    assert main(["run", str(d), "--quiet", "--backend", "interpreted", "--out", str(out),
                 "--batch", "g.den=[1.0,0.8,4.0],[1.0,2.0,4.0]"]) == 0
    capsys.readouterr()
    return out


def test_step_info_is_python_controls_on_the_same_system(step_result, capsys):
    r = Result.load(str(step_result))
    for b, den in enumerate(([1.0, 0.8, 4.0], [1.0, 2.0, 4.0])):
        want = ct.step_info(ct.tf([4.0], den), T=r.time, SettlingTimeThreshold=0.05)
        got = r.step_info("g.y", b, final=1.0)
        assert got["Overshoot"] == pytest.approx(want["Overshoot"], abs=1e-4)
        assert got["RiseTime"] == pytest.approx(want["RiseTime"], abs=1e-9)
        assert got["SettlingTime"] == pytest.approx(want["SettlingTime"], abs=1e-9)
    zeta = 0.2  # the closed form: 100 exp(-zeta pi / sqrt(1 - zeta^2)) = 52.66 %
    assert r.step_info("g.y", 0, final=1.0)["Overshoot"] == pytest.approx(
        100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2)), abs=0.01)
    assert main(["step-info", str(step_result), "g.y", "--final", "1", "--scenario", "0"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("g.den=[1.0,0.8,4.0]: g.y [any] step to 1: overshoot 52.66 %, rise "
                          "time 0.6 s (10-90 %), settling time 6.88 s (within 5 %), peak")
    # a window that holds the peak and the settling: the same figures
    whole, part = r.step_info("g.y", 0, final=1.0), r.step_info("g.y", 0, final=1.0, end_s=10)
    assert part == whole
    assert main(["step-info", str(step_result), "u.y"]) == 2  # no step: 1 -> 1
    assert "no step" in capsys.readouterr().err


def test_scenario_table_final_values_and_largest_errors(step_result, capsys):
    r = Result.load(str(step_result))
    assert main(["info", str(step_result), "--scenarios", "g.y", "--error", "g.y-u.y",
                 "--from", "10", "--to", "0.5 min"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("2 scenario(s), t = 10-20 s")
    keep = r.time >= 10
    for b, line in enumerate(lines[2:4]):
        final, largest, error = (float(x) for x in line.split()[-3:])
        y = r["g.y"][keep, b]
        assert final == pytest.approx(y[-1], rel=1e-5)
        assert largest == pytest.approx(np.max(np.abs(y)), rel=1e-5)
        assert error == pytest.approx(np.max(np.abs(y - 1.0)), rel=1e-5)
    assert main(["info", str(step_result), "--scenarios", "g.y", "--error", "g.y"]) == 2
    assert "expected SIGNAL-REFERENCE" in capsys.readouterr().err


def test_plot_overlay_and_time_window(step_result, tmp_path, capsys):
    r = Result.load(str(step_result))
    fig = r.plot("g.y", "u.y", scenarios=[1], overlay=True, start_s=2.0, end_s=5.0)
    (ax,) = fig.axes
    assert [line.get_label() for line in ax.lines] == ["g.y [any] g.den=[1.0,2.0,4.0]",
                                                       "u.y [any] g.den=[1.0,2.0,4.0]"]
    x = ax.lines[0].get_xdata()
    assert x[0] == pytest.approx(2.0) and x[-1] == pytest.approx(5.0)
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), r["g.y"][(r.time >= 2.0)
                                                                  & (r.time <= 5.0), 1])
    png = tmp_path / "p.png"
    assert main(["plot", str(step_result), "g.y", "u.y", "--overlay", "--from", "2",
                 "--out", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert main(["plot", str(step_result), "g.y", "--from", "30"]) == 2
    assert "no sample between 30.0 and inf s" in capsys.readouterr().err
