"""The block contract (_core): typed shape specs, StateVar sizes and initial values from the
parameters, states and draws the runtime hands the kernels in their declared shapes, and
the declaration sections of block docstrings written from the declarations."""

from __future__ import annotations

import os
import pydoc

import numpy as np
import pytest
import yaml

from acsflow.blocks._core import (
    DECLARED_SECTIONS,
    Block,
    ColsOf,
    In,
    Like,
    Out,
    Param,
    Rate,
    RowsOf,
    ShapeOf,
    StateVar,
)
from acsflow.blocks.continuous import Integrator, StateSpace
from acsflow.blocks.registry import REGISTRY
from acsflow.runtime.describe import describe_block
from acsflow.runtime.graph import resolve
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.scheduler import simulate
from acsflow.runtime.shapes import declared_shape, noise_shape, state_shape


def _one_line(exc: pytest.ExceptionInfo) -> str:
    text = str(exc.value)
    assert "\n" not in text
    return text


def test_string_shape_specs_are_refused_in_one_line():
    with pytest.raises(TypeError) as exc:
        In("u", shape="param:x0")
    assert "'param:x0' is not a tuple of ints or Like(...) or ShapeOf(...)" in _one_line(exc)
    with pytest.raises(TypeError):
        Out("y", (3, -1))
    with pytest.raises(TypeError, match="size 'param:b' is not an int"):
        StateVar("x", size="param:b")
    with pytest.raises(TypeError, match="give size or shape, not both"):
        StateVar("x", size=2, shape=(2,))


@pytest.mark.parametrize("decl, message", [
    (dict(inputs=(In("u", Like("v")),)), "port 'u': Like('v') names no input"),
    (dict(outputs=(Out("y", ShapeOf("k")),)), "port 'y': ShapeOf('k') names no parameter"),
    (dict(states=(StateVar("x", initial="x1"),)), "state 'x': initial 'x1' names no parameter"),
    (dict(states=(StateVar("x", shape=(2,)), StateVar("z"))), "must be the block's only state"),
    (dict(noise="param:k"), "noise 'param:k' is not an int >= 0 or ShapeOf(param)"),
    (dict(rate=Rate.discrete("period")), "rate: period 'period' names no parameter"),
])
def test_bad_declarations_fail_at_class_definition(decl, message):
    with pytest.raises(TypeError) as exc:
        type("Bad", (Block,), dict(decl, params=(Param("x0", 0.0),)))
    assert message in _one_line(exc) and "Bad:" in str(exc.value)


def test_shape_specs_resolve_from_parameters_and_inputs():
    values = {"x0": [1.0, 2.0], "B": [[1.0, 0.0, 2.0], [0.0, 1.0, 0.0]], "C": [1.0, 2.0]}
    assert declared_shape(ShapeOf("x0"), values, {}) == (2,)
    assert declared_shape(ColsOf("B"), values, {}) == (3,)
    assert declared_shape(RowsOf("B"), values, {}) == (2,)
    assert declared_shape(RowsOf("C"), values, {}) == ()  # a flat C: one scalar output
    assert declared_shape(Like("a"), values, {"a": (4,)}) == (4,)
    assert declared_shape(Like("a"), values, {}) is None  # not known yet


class _Buffer(Block):
    """A ring buffer sized by a parameter, its initial value a function of it.  y = x[0]

    Example
    -------
    ``buf: {type: _Buffer, params: {n: 3}}``
    """

    outputs = (Out("y", depends_on=()),)
    params = (Param("n", 3, kind="int", low=1), Param("start", 1.0))
    states = (StateVar("buf", size=lambda p: int(p.n), initial=lambda p: p.start * np.arange(p.n)),
              StateVar("count", initial="start"))
    rate = Rate.discrete(0.1)

    @staticmethod
    def output(t, x, u, p):
        return (x[0],)

    @staticmethod
    def update(t, x, u, p, w):
        return x


def test_state_sizes_and_initial_values_come_from_the_parameters():
    assert _Buffer.state_size({"n": 4, "start": 2.0}) == 5
    np.testing.assert_array_equal(BlockHarness(_Buffer, n=4, start=2.0).initial_state(),
                                  [0.0, 2.0, 4.0, 6.0, 2.0])
    batch = BlockHarness(_Buffer, scenarios=[{"start": 1.0}, {"start": -1.0}])
    np.testing.assert_array_equal(batch.initial_state(), [[0, 1, 2, 1], [0, -1, -2, -1]])
    with pytest.raises(ValueError, match="state 'buf' has sizes \\[2, 3\\] across the batch"):
        BlockHarness(_Buffer, scenarios=[{"n": 3}, {"n": 2}]).initial_state()
    assert StateSpace.state_size({"A": [[0, 1], [-2, -3]], "B": [0, 1], "C": [1, 0], "D": 0,
                                  "x0": 0.0}) == 2


def test_kernels_see_states_and_draws_in_their_declared_shape():
    """The runtime, not the kernel, chooses scalar or array: a float for shape (), an array
    of the declared shape otherwise (one scenario, as the compiled loop calls)."""
    scalar, matrix = BlockHarness(Integrator, x0=0.5), BlockHarness(Integrator, x0=[[1, 2]] * 2)
    assert isinstance(scalar.kernel_state(np.array([0.5])), float)
    assert matrix.kernel_state(np.arange(4.0)).shape == (2, 2)
    assert state_shape(Integrator, {"x0": [1.0, 2.0]}) == (2,)
    assert state_shape(StateSpace, {"x0": 0.0}) is None  # sized, not shaped: flat (nx,)
    dist = REGISTRY["Disturbance"]
    assert noise_shape(dist, {"sigma": 1.0}) == () and noise_shape(dist, {"sigma": [1, 2]}) == (2,)
    got = matrix.outputs(x=np.arange(4.0), u=np.ones((2, 2)))["y"]
    np.testing.assert_array_equal(got, [[0.0, 1.0], [2.0, 3.0]])


def test_a_matrix_state_runs_alike_in_both_backends(tmp_path):
    """A (2, 2) Integrator and UnitDelay behind a (2, 2) Constant: the interpreter and the
    generated loop (Python tier: no compile) shape the state alike; closed forms
    y = x0 + c·t and the delay's last sample of it."""
    from acsflow.runtime.compiled import simulate_compiled

    c, x0 = [[1.0, -2.0], [0.5, 3.0]], [[0.0, 1.0], [2.0, -1.0]]
    doc = {"schema": 1,
           "blocks": {"c": {"type": "Constant", "params": {"value": c}},
                      "integ": {"type": "Integrator", "params": {"x0": x0}},
                      "delay": {"type": "UnitDelay", "params": {"period_s": 0.1,
                                                                "x0": [list(r) for r in x0]}}},
           "connections": ["c.y -> integ.u", "integ.y -> delay.u"],
           "simulation": {"dt": 0.05, "duration": 1.0, "integrator": "rk4", "seed": 1},
           "log": {"signals": ["integ.y", "delay.y"]}}
    path = os.path.join(str(tmp_path), "matrix.yaml")
    with open(path, "w", encoding="utf-8") as fh:
        yaml.safe_dump(doc, fh)
    plan = resolve(load_diagram(path, REGISTRY))
    ri = simulate(plan)
    rp = simulate_compiled(plan, tier="python")
    t = ri.time[:, None, None, None]
    np.testing.assert_allclose(ri["integ.y"], np.asarray(x0) + np.asarray(c) * t, rtol=1e-12,
                               atol=1e-12)
    for key in ("integ.y", "delay.y"):
        np.testing.assert_array_equal(rp[key], ri[key], err_msg=key)
    np.testing.assert_array_equal(ri["delay.y"][4], ri["integ.y"][2])  # held from t = 0.1


def test_docstrings_show_the_sections_written_from_the_declarations():
    text = pydoc.render_doc(Integrator, renderer=pydoc.plaintext)
    for section in DECLARED_SECTIONS:
        assert f"{section}\n |  {'-' * len(section)}" in text, section
    assert "x0 : array, default 0.0, unit of:u*s (initial state, in y's unit)" in text
    assert "y : out, shape of x0, unit of:u*s" in text
    assert "y depends on no input (state only)" in text
    assert text.index("Feedthrough") < text.index("Example")  # the example stays last
    full = describe_block("Integrator", Integrator, full=True)
    assert "    State\n" not in full and "State\n-----\nx : shape of x0, unit 1, initial x0" in full
    assert "orbit_period_s : float, default 5700.0, unit s, > 0 (orbital period [R])" in \
        REGISTRY["Disturbance"].__doc__
    assert "Standard-normal draws per update: as many as sigma has elements" in \
        REGISTRY["Disturbance"].__doc__


def test_a_docstring_that_writes_the_sections_keeps_its_own():
    class Written(Block):
        """Summary.

        Ports
        -----
        y : out, the value (written by hand)

        Example
        -------
        ``w: {type: Written}``
        """

        outputs = (Out("y", depends_on=()),)

    assert "written by hand" in Written.__doc__ and "State\n" not in Written.__doc__
