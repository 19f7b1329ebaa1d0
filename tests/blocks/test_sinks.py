"""Scope in isolation: a marker for logging that computes nothing."""

import numba
import numpy as np
import pytest
import yaml

from acsflow.blocks.sinks import BLOCKS, Scope
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError


def test_scope_has_one_input_and_no_outputs():
    assert [i.name for i in Scope.inputs] == ["u"] and Scope.outputs == ()
    assert Scope.states == () and Scope.rate.kind == "inherited"


@pytest.mark.parametrize("u", [1.0, [1.0, 2.0, 3.0], np.eye(3)])
def test_scope_accepts_any_shape_and_outputs_nothing(u):
    h = BlockHarness(Scope)
    assert h.outputs(u=u) == {}
    assert h.input_shapes({"u": u}) == {"u": np.shape(u)}


def test_scope_over_time():
    r = BlockHarness(Scope).simulate(1.0, 0.5, u=np.sin)
    assert set(r) == {"time", "state"} and r["state"].shape == (3, 0)


def test_scope_has_no_parameters():
    with pytest.raises(ParamError, match="unknown parameter 'file' of Scope"):
        BlockHarness(Scope, file=1.0)


@pytest.mark.parametrize("block", BLOCKS)
def test_declared_feedthrough_matches_measured(block):
    h = BlockHarness(block)
    assert h.declared_feedthrough() == h.feedthrough(u=1.0) == {}


def test_batch_equals_separate_harnesses():
    assert BlockHarness(Scope, scenarios=[{}, {}]).outputs(u=[1.0, 2.0]) == {}


@pytest.mark.parametrize("u", [1.0, [1.0, 2.0]])
def test_kernels_compile_with_numba(u, check_numba):
    check_numba(Scope, {}, {"u": u})
    uu = Scope.InputTuple(u=np.asarray(u, dtype=float) if np.ndim(u) else u)
    assert numba.njit(Scope.output)(0.0, np.zeros(0), uu, Scope.ParamTuple()) == ()


def test_vectorised_batch_equals_three_scenarios(check_batch):
    assert check_batch(Scope, [{}, {}, {}], [{"u": [1.0, 2.0]}, {"u": [3.0, 4.0]},
                                             {"u": [5.0, 6.0]}]) == {}


@pytest.mark.parametrize("block", BLOCKS)
def test_docstring_example_builds(block):
    """The one-line YAML Example names the block and its parameters resolve."""
    example = block.__doc__.split("Example")[-1].split("``")[1]
    ((_, spec),) = yaml.safe_load(example).items()
    assert spec["type"] == block.__name__
    BlockHarness(block, **spec["params"])
