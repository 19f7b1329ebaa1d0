"""Graph resolution: wire checks, rates, algebraic loops, a deterministic call schedule."""

from __future__ import annotations

import os
import textwrap

import numpy as np
import pytest

from acsflow.blocks._core import Block, In, Out
from acsflow.blocks.registry import REGISTRY
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.errors import DiagramError
from acsflow.runtime.graph import DISCRETE, resolve
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.scheduler import simulate

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def write(folder, name: str, text: str) -> str:
    path = os.path.join(str(folder), name)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(textwrap.dedent(text).lstrip("\n"))
    return path


def plan_of(path, registry=REGISTRY, **kw):
    return resolve(load_diagram(path, registry, **kw))


def diagram(blocks: str, connections: str, sim: str = "{dt: 0.01, duration: 0.1}") -> str:
    """A diagram text; ``blocks`` start at line 3, one per line."""
    return ("schema: 1\nblocks:\n" + textwrap.indent(textwrap.dedent(blocks).strip(), "  ")
            + "\nconnections:\n" + textwrap.indent(textwrap.dedent(connections).strip(), "  ")
            + f"\nsimulation: {sim}\n")


# ----- wire checks --------------------------------------------------------------------
def test_shape_mismatch_on_wire(tmp_path):
    p = write(tmp_path, "d.yaml", diagram("""
        v: {type: Constant, params: {value: [1.0, 2.0]}}
        split: {type: Demux}
        """, """
        - v.y -> split.u
        """))
    with pytest.raises(DiagramError, match=r"d\.yaml:6: connections\[0\]: shape mismatch: "
                                           r"v\.y is \(2,\), split\.u expects \(3,\)"):
        plan_of(p)


def test_shape_mismatch_through_like_ports(tmp_path):
    # Sum.b is like:a; a scalar into a and a 3-vector into b do not agree.
    p = write(tmp_path, "d.yaml", diagram("""
        s: {type: Constant}
        v: {type: Constant, params: {value: [1.0, 2.0, 3.0]}}
        add: {type: Sum}
        """, """
        - s.y -> add.a
        - v.y -> add.b
        """))
    with pytest.raises(DiagramError, match=r"d\.yaml:8: connections\[1\]: shape mismatch: "
                                           r"v\.y is \(3,\), add\.b expects \(\)"):
        plan_of(p)


MOTOR_DRIVERS = """
        zero: {type: Constant, params: {value: 0.0}}
        body: {type: Body1Axis}
        motor: {type: MotorTorqueControl}
"""


def test_unit_mismatch_on_wire(tmp_path):
    p = write(tmp_path, "d.yaml", diagram(MOTOR_DRIVERS, """
        - zero.y -> body.torque
        - zero.y -> body.disturbance
        - body.rate -> motor.command
        - zero.y -> motor.v_speed
        - zero.y -> motor.v_emf
        - zero.y -> motor.i_max
        """))
    with pytest.raises(DiagramError, match=r"d\.yaml:9: connections\[2\]: unit mismatch: "
                                           r"body\.rate is in rad/s, motor\.command expects V"):
        plan_of(p)


def test_unit_passes_through_like_ports(tmp_path):
    # Gain's output unit is 'any' so rad/s -> Gain -> V is not caught, but Sensor
    # passes its input's unit through (like:u), so rad/s -> Sensor -> V is.
    p = DiagramBuilder("d")
    p.add("zero", "Constant", params={"value": 0.0})
    p.add("body", "Body1Axis")
    p.add("motor", "MotorTorqueControl")
    p.add("sense", "Sensor")
    p.connect("zero.y", "body.torque")
    p.connect("zero.y", "body.disturbance")
    p.connect("body.rate", "sense.u")
    p.connect("sense.y", "motor.command")
    p.connect("zero.y", "motor.v_speed")
    p.connect("zero.y", "motor.v_emf")
    p.connect("zero.y", "motor.i_max")
    p.simulation(dt=0.01, duration=0.1)
    with pytest.raises(DiagramError, match=r"unit mismatch: sense\.y is in rad/s, "
                                           r"motor\.command expects V"):
        plan_of(p)


class IntSource(Block):
    """A test-only source with an integer output (no library block has one)."""

    outputs = (Out("n", (), dtype="int64", depends_on=()),)

    @staticmethod
    def output(t, x, u, p):
        return (0,)


class FloatSink(Block):
    """A test-only sink with a float input."""

    inputs = (In("u", ()),)


def test_dtype_mismatch_on_wire(tmp_path):
    registry = dict(REGISTRY, IntSource=IntSource, FloatSink=FloatSink)
    p = write(tmp_path, "d.yaml", diagram("""
        src: {type: IntSource}
        sink: {type: FloatSink}
        """, """
        - src.n -> sink.u
        """))
    with pytest.raises(DiagramError, match=r"d\.yaml:6: connections\[0\]: dtype mismatch: "
                                           r"src\.n is int64, sink\.u expects float64"):
        plan_of(p, registry)


# ----- rates --------------------------------------------------------------------------
def test_rate_mismatch(tmp_path):
    p = write(tmp_path, "d.yaml", diagram("""
        c: {type: Constant}
        hold: {type: ZeroOrderHold, params: {period_s: 0.015}}
        """, """
        - c.y -> hold.u
        """))
    with pytest.raises(DiagramError, match=r"d\.yaml:4: blocks\.hold\.params\.period_s: rate "
                                           r"mismatch: hold has period 0\.015 s, not a whole "
                                           r"number of base steps dt = 0\.01 s"):
        plan_of(p)


def test_rates_resolved(tmp_path):
    p = DiagramBuilder("d")
    p.add("c", "Constant")
    p.add("hold", "ZeroOrderHold", params={"period_s": 0.05})
    p.add("g", "Gain")
    p.add("lag", "FirstOrderLag")
    p.connect("c.y", "hold.u")
    p.connect("hold.y", "g.u")
    p.connect("g.y", "lag.u")
    p.simulation(dt=0.01, duration=0.1)
    plan = plan_of(p)
    assert plan.node("hold").kind == DISCRETE and plan.node("hold").every == 5
    assert plan.node("g").kind == DISCRETE and plan.node("g").every == 5  # inherited
    assert plan.node("lag").kind == "continuous"


def test_non_harmonic_rates_into_one_block(tmp_path):
    p = write(tmp_path, "d.yaml", diagram("""
        c: {type: Constant}
        h2: {type: ZeroOrderHold, params: {period_s: 0.02}}
        h3: {type: ZeroOrderHold, params: {period_s: 0.03}}
        add: {type: Sum}
        """, """
        - c.y -> h2.u
        - c.y -> h3.u
        - h2.y -> add.a
        - h3.y -> add.b
        """))
    with pytest.raises(DiagramError, match=r"d\.yaml:6: blocks\.add: rate mismatch: add is "
                                           r"driven at periods .* not multiples"):
        plan_of(p)


# ----- algebraic loops ----------------------------------------------------------------
def test_algebraic_loop_hop_by_hop(tmp_path):
    p = write(tmp_path, "d.yaml", diagram("""
        c: {type: Constant}
        add: {type: Sum, params: {sign_b: -1.0}}
        g: {type: Gain, params: {k: 2.0}}
        """, """
        - c.y -> add.a
        - g.y -> add.b
        - add.y -> g.u
        """))
    with pytest.raises(DiagramError) as info:
        plan_of(p)
    message = str(info.value)
    assert "\n" not in message
    assert "algebraic loop: " in message
    assert "algebraic loop: add.y -> g.u -> g.y -> add.b -> add.y (" in message  # both ports
    assert message.startswith(f"{p}:") and "connections[" in message


def test_algebraic_loop_names_both_ports_of_every_hop_through_three_blocks(tmp_path):
    """Each hop is an output, the input it drives, and the output of that block which
    reads it directly; the loop starts at its first output by name."""
    p = write(tmp_path, "d.yaml", diagram("""
        c: {type: Constant}
        sub: {type: Sum, params: {sign_b: -1.0}}
        k: {type: Gain, params: {k: 2.0}}
        sat: {type: Saturation, params: {lower: -1.0, upper: 1.0}}
        """, """
        - c.y -> sub.a
        - sat.y -> sub.b
        - sub.y -> k.u
        - k.y -> sat.u
        """))
    with pytest.raises(DiagramError) as info:
        plan_of(p)
    assert ("algebraic loop: k.y -> sat.u -> sat.y -> sub.b -> sub.y -> k.u -> k.y ("
            in str(info.value))


def test_state_breaks_the_loop(tmp_path):
    # The same loop through an Integrator (output reads state only) is not algebraic.
    p = DiagramBuilder("d")
    p.add("c", "Constant")
    p.add("add", "Sum", params={"sign_b": -1.0})
    p.add("integ", "Integrator")
    p.connect("c.y", "add.a")
    p.connect("integ.y", "add.b")
    p.connect("add.y", "integ.u")
    p.simulation(dt=0.01, duration=0.1)
    plan = plan_of(p)
    order = [plan.nodes[i].path for i in plan.schedule]
    assert order.index("integ") < order.index("add")


# ----- call schedule ------------------------------------------------------------------
def test_schedule_is_deterministic():
    axis = os.path.join(ROOT, "diagrams", "axis.yaml")
    a, b = plan_of(axis), plan_of(axis)
    paths = [[p.nodes[i].path for i in p.schedule] for p in (a, b)]
    assert paths[0] == paths[1]
    assert a.describe() == b.describe()


def test_schedule_independent_of_listing_order(tmp_path):
    blocks = [("c", "Constant"), ("g1", "Gain"), ("g2", "Gain"), ("add", "Sum"),
              ("lag", "FirstOrderLag")]
    wires = [("c.y", "g1.u"), ("c.y", "g2.u"), ("g1.y", "add.a"), ("g2.y", "add.b"),
             ("add.y", "lag.u")]
    forward, backward = DiagramBuilder("f"), DiagramBuilder("b")
    for name, kind in blocks:
        forward.add(name, kind)
    for name, kind in blocks[::-1]:
        backward.add(name, kind)
    for b in (forward, backward):
        for src, dst in wires:
            b.connect(src, dst)
    forward, backward = plan_of(forward), plan_of(backward)
    order = [forward.nodes[i].path for i in forward.schedule]
    assert order == [backward.nodes[i].path for i in backward.schedule]
    assert order.index("c") < order.index("g1") < order.index("add")
    assert order.index("g2") < order.index("add")


def rotor_ripple(loop: bool = False) -> DiagramBuilder:
    """Constant torques into a Rotor whose ripple input comes from MotorDisturbances (driven
    by the rotor's angle and speed: state outputs); ``loop``: a Gain fed by the reaction
    torque drives the ripple input instead (a genuine algebraic loop)."""
    b = DiagramBuilder("d")
    b.add("tm", "Constant", params={"value": 0.01})
    b.add("fr", "Constant", params={"value": 0.002})
    b.add("nz", "Constant", params={"value": 0.0005})
    b.add("rotor", "Rotor", params={"omega0": 30.0})
    b.connect("tm.y", "rotor.motor_torque")
    b.connect("fr.y", "rotor.friction")
    b.connect("nz.y", "rotor.noise")
    if loop:
        b.add("ripple", "Gain")
        b.connect("rotor.reaction_torque", "ripple.u")
        b.connect("ripple.y", "rotor.ripple")
    else:
        b.add("ripple", "MotorDisturbances", params={"cogging_c": 0.003})
        b.connect("tm.y", "ripple.tau_m")
        b.connect("rotor.angle", "ripple.theta")
        b.connect("rotor.speed", "ripple.omega")
        b.connect("ripple.ripple", "rotor.ripple")
        b.log("rotor.reaction_torque", "ripple.ripple")
    b.simulation(dt=0.01, duration=0.1)
    return b


def test_mixed_feedthrough_scheduled_without_false_loop(tmp_path):
    p = rotor_ripple()
    plan = plan_of(p)
    order = [plan.nodes[i].path for i in plan.schedule]
    # rotor first for its state outputs, then ripple, then rotor again for the torque
    assert order.count("rotor") == 2
    first, second = (i for i, name in enumerate(order) if name == "rotor")
    assert first < order.index("ripple") < second
    # and the torque computed at each tick uses that tick's ripple
    r = simulate(plan)
    ripple = r["ripple.ripple"][:, 0]
    assert np.any(np.abs(ripple) > 1e-4)
    np.testing.assert_allclose(r["rotor.reaction_torque"][:, 0],
                               -(0.01 + ripple - 0.002 + 0.0005), rtol=0, atol=1e-15)


def test_mixed_feedthrough_true_loop_still_found(tmp_path):
    # Feeding the reaction torque (which reads the ripple input) back into the ripple
    # input is a genuine algebraic loop.
    p = rotor_ripple(loop=True)
    with pytest.raises(DiagramError, match=r"algebraic loop: .*rotor\.reaction_torque"):
        plan_of(p)


def test_axis_rotor_called_twice():
    plan = plan_of(os.path.join(ROOT, "diagrams", "axis.yaml"))
    order = [plan.nodes[i].path for i in plan.schedule]
    assert order.count("wheel/rotor") == 2
    assert len(set(order)) == len(plan.nodes)
