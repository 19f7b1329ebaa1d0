"""The DiagramBuilder: what it builds equals what the loader makes of its file, errors name
the Python call, and every committed diagram survives load -> builder -> to_yaml -> load."""

from __future__ import annotations

import glob
import inspect
import os

import numpy as np
import pytest

from acsflow.blocks._core import Block, In, Like, Out
from acsflow.blocks.registry import REGISTRY
from acsflow.fdi.registry import REGISTRY as FDI_REGISTRY
from acsflow.runtime import codegen
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.errors import DiagramError
from acsflow.runtime.graph import resolve
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.scheduler import simulate
from acsflow.runtime.yamlfile import load_yaml

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DIAGRAMS = sorted(p for p in glob.glob(os.path.join(ROOT, "diagrams", "**", "*.yaml"),
                                        recursive=True) if "blocks" in load_yaml(p))
"""Every diagram file in diagrams/ (not the scenario files there)."""


def _value_key(value):
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, list | tuple):
        return tuple(_value_key(v) for v in value)
    if isinstance(value, dict):
        return tuple((k, _value_key(v)) for k, v in value.items())
    return (type(value).__name__, str(value) if isinstance(value, str) else value)


def structure(flat) -> tuple:
    """Everything of a FlatDiagram a run depends on (not where each part was written)."""
    nodes = tuple((p, n.block.__qualname__, _value_key(n.params), tuple(sorted(
        n.param_units.items()))) for p, n in flat.nodes.items())
    wires = tuple((str(w.src), str(w.dst)) for w in flat.wires)
    return (flat.name, nodes, wires, flat.simulation, flat.log,
            _value_key(flat.parameters))


def _plan_outcome(flat) -> str:
    """The generated loop of the resolved plan, or what resolving it says (without places)."""
    try:
        return codegen.generate(resolve(flat))
    except DiagramError as exc:
        return "\n".join(message for _, message in exc.problems)


def test_every_committed_diagram_round_trips(tmp_path):
    """load -> builder -> to_yaml -> load: the same flat structure and the same plan (the
    code generator's text of the resolved plan, or the same resolve errors) for each file in
    diagrams/."""
    assert len(DIAGRAMS) >= 30
    for path in DIAGRAMS:
        text = DiagramBuilder.from_file(path).to_yaml()
        copy = tmp_path / os.path.relpath(path, ROOT)  # library lookup finds its subsystems
        copy.parent.mkdir(parents=True, exist_ok=True)
        copy.write_text(text)
        first = load_diagram(path, FDI_REGISTRY)
        again = load_diagram(str(copy), FDI_REGISTRY)
        assert structure(again) == structure(first), path
        assert _plan_outcome(again) == _plan_outcome(first), path


def test_a_file_and_a_builder_are_one_document_type(tmp_path):
    """The loader flattens documents (runtime/document.py): a file read into one gives the
    path's diagram, a builder is one, and a broken file's errors name the same file:line
    whichever way it comes in."""
    from acsflow.runtime.document import DiagramDocument

    path = os.path.join(ROOT, "diagrams", "axis.yaml")
    read = DiagramDocument.read(path)
    assert isinstance(DiagramBuilder.from_file(path), DiagramDocument)
    assert structure(load_diagram(read, FDI_REGISTRY)) == structure(load_diagram(path,
                                                                                FDI_REGISTRY))
    bad = tmp_path / "bad.yaml"
    bad.write_text("schema: 1\nblocks:\n  c: {type: Constant}\n  g: {type: Gian}\n")
    with pytest.raises(DiagramError) as as_path:
        load_diagram(str(bad), REGISTRY)
    with pytest.raises(DiagramError) as as_document:
        load_diagram(DiagramDocument.read(str(bad)), REGISTRY)
    assert str(as_document.value) == str(as_path.value)
    assert f"{bad}:4" in str(as_path.value) and "unknown block type 'Gian'" in str(as_path.value)


def _lag_builder(folder=None) -> DiagramBuilder:
    b = DiagramBuilder("lag", "a step through a gain into a first-order lag", folder=folder)
    k = b.parameter("gain_k", 3.0, note="V/V")
    c = b.add("c", "Constant", params={"value": 2.0})
    g = b.add("g", "Gain", params={"k": k})
    lag = b.add("lag", "FirstOrderLag", params={"tau_s": 0.5})
    b.connect(c.out("y"), g.inp("u"))
    b.connect("g.y", "lag.u")
    b.simulation(dt=0.01, duration=2.0, seed=3)
    b.log(lag.out("y"), every=0.5)
    return b


def test_built_diagram_equals_its_file_and_runs_the_closed_form(tmp_path):
    b = _lag_builder()
    flat = b.build()
    path = tmp_path / "lag.yaml"
    path.write_text(b.to_yaml())
    assert structure(load_diagram(str(path), REGISTRY)) == structure(flat)
    assert "gain_k: 3.0   # V/V" in b.to_yaml()
    res = simulate(resolve(flat))
    t = res.time
    y = res.signals["lag.y"][:, 0]
    np.testing.assert_allclose(y, 6.0 * (1 - np.exp(-t / 0.5)), atol=1e-6)  # rk4, dt 0.01
    assert list(t) == [0.0, 0.5, 1.0, 1.5, 2.0]
    assert flat.simulation.seeds == (3,)


def test_overrides_reach_a_builders_parameters():
    b = _lag_builder()
    flat = b.build(scenarios=[{"gain_k": 1.0}, {"gain_k": 4.0}])
    assert [p["k"] for p in flat.nodes["g"].params] == [1.0, 4.0]


def test_errors_name_the_python_file_and_line_of_the_call():
    b = _lag_builder()
    here = inspect.currentframe().f_lineno
    b.connect("g.y", "lagg.u")
    b.connect("c.z", "lag.u")
    b.add("h", "Gian")
    with pytest.raises(DiagramError) as err:
        b.build()
    lines = str(err.value).splitlines()
    assert lines == [
        f"{__file__}:{here + 3}: blocks.h.type: unknown block type 'Gian' (did you mean "
        "'Gain'?)",
        f"{__file__}:{here + 1}: connections[2]: unknown block 'lagg' (did you mean 'lag'?)",
        f"{__file__}:{here + 2}: connections[3]: Constant 'c' has no output 'z' (it has: y)",
    ]


def test_double_driver_and_unit_mismatch_are_the_resolvers():
    b = DiagramBuilder("two")
    b.add("a", "Constant")
    b.add("b", "Constant")
    b.add("body", "Body1Axis")
    b.connect("a.y", "body.torque")
    line = inspect.currentframe().f_lineno + 1
    b.connect("b.y", "body.torque")
    b.connect("a.y", "body.disturbance")
    with pytest.raises(DiagramError, match=rf"{__file__}:{line}: connections\[1\]: "
                                           r"input body\.torque is driven twice"):
        resolve(b.build())


def test_a_builder_and_a_file_as_subsystems(tmp_path):
    inner = _lag_builder()
    inner.inport("u", "lag.u", value=0.0)
    inner.outport("y", "lag.y")
    top = DiagramBuilder("top", folder=str(tmp_path))
    src = top.add("src", "Constant", params={"value": 1.0})
    sub = top.add("sub", inner)
    top.add("wheel", "wheel.yaml")  # found in the library from any folder
    top.connect(src.out("y"), sub.inp("u"))
    top.log(sub.out("y"))
    flat = top.build()
    assert {"sub/lag", "wheel/motor"} <= set(flat.nodes)
    assert ("src.y", "sub/lag.u") in {(str(w.src), str(w.dst)) for w in flat.wires}
    assert flat.log.signals[0][0] == "sub.y"
    top.save(str(tmp_path / "top.yaml"))  # lag.yaml beside it
    assert "sub: {type: lag.yaml}" in (tmp_path / "top.yaml").read_text()
    again = load_diagram(str(tmp_path / "top.yaml"), REGISTRY)
    assert structure(again)[1:] == structure(flat)[1:]


class Twice(Block):
    """y = 2 u (a block of one's own, in no registry)."""

    inputs = (In("u", shape=Like("u")),)
    outputs = (Out("y", shape=Like("u"), depends_on=("u",)),)

    @staticmethod
    def output(t, x, u, p):
        return (2.0 * u.u,)


def test_a_block_class_need_not_be_registered():
    b = DiagramBuilder("own")
    b.add("c", "Constant", params={"value": 1.5})
    b.add("t", Twice)
    b.connect("c.y", "t.u")
    flat = b.build()
    assert flat.nodes["t"].block is Twice
    assert "t: {type: Twice}" in b.to_yaml()


def test_rate_sets_the_period_parameter_of_a_discrete_block():
    b = DiagramBuilder("zoh")
    b.add("c", "Constant")
    b.add("hold", "ZeroOrderHold", rate=0.5)
    b.connect("c.y", "hold.u")
    node = b.build().nodes["hold"]
    assert node.block.period_s(node.params[0]) == 0.5
    with pytest.raises(TypeError, match="rate= needs a block class whose period is a parameter"):
        b.add("g", "Gain", rate=0.5)


def test_strings_that_read_as_numbers_stay_strings(tmp_path):
    b = DiagramBuilder("texts")
    b.parameter("a", "1e-3")
    b.parameter("b", "yes")
    b.parameter("c", 1e-3)
    b.parameter("d", [[1.0, 2.5e20], [np.float64(-0.1), 3]])
    b.add("k", "Constant", params={"value": "2 N*m"})
    path = tmp_path / "t.yaml"
    path.write_text(b.to_yaml())
    values = load_diagram(str(path), REGISTRY).parameters
    assert values == {"a": "1e-3", "b": "yes", "c": 1e-3, "d": [[1.0, 2.5e20], [-0.1, 3]]}


def test_log_every_alone_logs_every_output():
    b = DiagramBuilder("all")
    b.add("c", "Constant")
    b.add("g", "Gain")
    b.connect("c.y", "g.u")
    b.log(every=0.5)
    flat = b.build()
    assert [key for key, _ in flat.log.signals] == ["c.y", "g.y"] and flat.log.every_s == 0.5
