"""Linearisation (runtime/linearize.py, ``acsflow linearize``, ``api.linearize``) against
closed forms and against the PID design's own linear model (python-control)."""

from __future__ import annotations

import os

import control as ct
import numpy as np
import pytest

import acsflow.api as af
from acsflow import design_pid
from acsflow.cli import main
from acsflow.registry import REGISTRY
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.graph import resolve
from acsflow.runtime.linearize import LinearizeError, linear_model
from acsflow.runtime.loader import load_diagram

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
AXIS = os.path.join(ROOT, "diagrams", "axis.yaml")

def loop(accumulator: bool = False) -> DiagramBuilder:
    """1 -> (+) -> StateSpace -> 0.1-s hold -> lag -> (-); ``accumulator``: beside it, a
    UnitDelay adding 1 at each hit (no steady state), logged with the lag."""
    b = DiagramBuilder("loop")
    b.add("ref", "Constant", params={"value": 1.0})
    b.add("err", "Sum", params={"sign_b": -1.0})
    b.add("plant", "StateSpace", params={"A": [[0.0, 1.0], [-4.0, -0.4]], "B": [0.0, 1.0],
                                         "C": [1.0, 0.0], "D": 0.5})
    b.add("hold", "ZeroOrderHold", params={"period_s": 0.1})
    if accumulator:
        b.add("one", "Constant", params={"value": 1.0})
        b.add("add", "Sum")
        b.add("acc", "UnitDelay", params={"period_s": 0.1})
        b.connect("one.y", "add.a")
        b.connect("acc.y", "add.b")
        b.connect("add.y", "acc.u")
        b.log("acc.y", "lag.y")
    b.add("lag", "FirstOrderLag", params={"tau_s": 0.5})
    b.connect("ref.y", "err.a")
    b.connect("lag.y", "err.b")
    b.connect("err.y", "plant.u")
    b.connect("plant.y", "hold.u")
    b.connect("hold.y", "lag.u")
    b.simulation(dt=0.01, duration=2.0)
    return b


def plan_of(tmp_path, diagram: DiagramBuilder, scenario=None):
    path = diagram.save(str(tmp_path / "d.yaml"))
    return resolve(load_diagram(path, REGISTRY, [scenario or {}]))


def test_a_loop_of_known_matrices(tmp_path):
    """u -> (+) -> StateSpace -> ZOH -> lag -> (-): A, B, C, D of the closed form; the
    discrete hold passes its input at steady state."""
    lin = linear_model(plan_of(tmp_path, loop()), ["err.a"], ["plant.y", "lag.y"], at_s=0.7)
    a, b = np.array([[0.0, 1.0], [-4.0, -0.4]]), np.array([[0.0], [1.0]])
    c, d, tau = np.array([[1.0, 0.0]]), 0.5, 0.5
    # x = [lag, plant x1, plant x2] in plan order; e = u - lag, y = C x + d e
    want_a = np.block([[np.array([[-(1 + d) / tau]]), c / tau],
                       [-b, a]])
    want_b = np.vstack([[d / tau], b])
    sys = lin.sys
    assert sys.state_labels == ["lag:x", "plant:x[0]", "plant:x[1]"]
    assert sys.input_labels == ["err:a"] and sys.output_labels == ["plant:y", "lag:y"]
    assert np.allclose(sys.A, want_a, atol=1e-8) and np.allclose(sys.B, want_b, atol=1e-8)
    assert np.allclose(sys.C, [[-d, 1.0, 0.0], [1.0, 0.0, 0.0]], atol=1e-8)
    assert np.allclose(sys.D, [[d], [0.0]], atol=1e-8)
    assert lin.held == [] and lin.at_s == pytest.approx(0.7)


def test_the_axis_loop_is_the_pid_designs_linear_model():
    """diagrams/axis.yaml at rest (the wheel's driver, a discrete block, at its steady
    state; the torque ripple off) against design_pid.loops's derivative-on-measurement
    loop: same poles, same frequency response."""
    for axis, inertia in design_pid.AXES.items():
        kd = -60.0 * inertia
        got, want, diff = design_pid.linearised_check(inertia, kd, 0.2, 0.002)
        assert np.allclose(got, want, rtol=1e-7), axis
        assert diff < 1e-7, axis


def test_a_discrete_block_without_a_steady_state_is_held(tmp_path):
    """An accumulator (x+ = x + 1) has no fixed point: held at the operating point, named;
    the loop beside it is linearised as before."""
    lin = linear_model(plan_of(tmp_path, loop(accumulator=True)), ["err.a"], ["plant.y", "acc.y"],
                       at_s=0.5)
    assert lin.held == ["acc"]
    plain = linear_model(plan_of(tmp_path, loop()), ["err.a"], ["plant.y"], at_s=0.5)
    assert np.allclose(lin.sys.A, plain.sys.A, atol=1e-8)
    assert np.allclose(lin.sys.C[1], 0.0) and lin.sys.D[1, 0] == 0.0  # held: no response


def test_names_are_checked_and_one_scenario_is_linearised(tmp_path):
    plan = plan_of(tmp_path, loop())
    with pytest.raises(LinearizeError, match=r"'plant\.yy': not a leaf block's output port "
                                             r"or a logged signal \(did you mean 'plant\.y'\?\)"):
        linear_model(plan, ["err.a"], ["plant.yy"])
    two = resolve(load_diagram(str(tmp_path / "d.yaml"), REGISTRY, [{}, {}]))
    with pytest.raises(LinearizeError, match="one scenario"):
        linear_model(two, ["err.a"], ["plant.y"])


def test_command_and_api(tmp_path, capsys):
    out = tmp_path / "lin.npz"
    assert main(["linearize", AXIS, "--inputs", "error.a", "--outputs", "body.angle",
                 "--set", "setpoint_deg=0", "--set", "wheel.ripple_scale=0",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "error:a -> body:angle: poles -0.1892±0.1738j, -0.002003; zeros -0.00198; " \
           "DC gain 1 [rad/rad]" in text
    with np.load(out) as f:
        assert f["A"].shape == (9, 9) and list(f["inputs"]) == ["error:a"]
    sys = af.load(AXIS).set(setpoint_deg=0.0).set({"wheel.ripple_scale": 0.0}).linearize(
        ["error.a"], ["body.angle"])
    assert isinstance(sys, ct.StateSpace) and sys.nstates == 9
    assert ct.dcgain(ct.minreal(ct.ss2tf(sys), verbose=False)) == pytest.approx(1.0, rel=1e-6)
    assert main(["linearize", AXIS, "--inputs", "wheel.command", "--outputs", "body.angle"]) == 2
    assert "did you mean 'wheel/motor.command'?" in capsys.readouterr().err
