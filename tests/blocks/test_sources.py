"""Constant, Step and Clock in isolation."""

import numpy as np
import pytest
import yaml

from acsflow.blocks.sources import BLOCKS, Clock, Constant, Step
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError


def test_constant_scalar_and_vector():
    assert BlockHarness(Constant, value=2.5).outputs()["y"] == 2.5
    y = BlockHarness(Constant, value=[[1.0, 2.0], [3.0, 4.0]]).outputs()["y"]
    np.testing.assert_array_equal(y, [[1.0, 2.0], [3.0, 4.0]])


def test_constant_output_does_not_alias_its_parameter():
    h = BlockHarness(Constant, value=[1.0, 2.0])
    h.outputs()["y"][:] = 99.0
    np.testing.assert_array_equal(h.outputs()["y"], [1.0, 2.0])


def test_constant_over_time():
    r = BlockHarness(Constant, value=[1.0, -1.0]).simulate(1.0, dt=0.1)
    assert r["y"].shape == (11, 2)
    np.testing.assert_array_equal(r["y"], np.tile([1.0, -1.0], (11, 1)))


def test_step_before_at_and_after():
    h = BlockHarness(Step, step_time_s=2.0, initial=-1.0, final=3.0)
    assert h.outputs(t=0.0)["y"] == -1.0
    assert h.outputs(t=1.999)["y"] == -1.0
    assert h.outputs(t=2.0)["y"] == 3.0
    assert h.outputs(t=50.0)["y"] == 3.0


def test_step_defaults_unit_step_at_one_second():
    r = BlockHarness(Step).simulate(2.0, dt=0.5)
    np.testing.assert_array_equal(r["y"], [0.0, 0.0, 1.0, 1.0, 1.0])


def test_clock_is_time():
    r = BlockHarness(Clock).simulate(3.0, dt=0.25)
    np.testing.assert_array_equal(r["y"], r["time"])


def test_clock_batched_has_batch_axis():
    h = BlockHarness(Clock, scenarios=[{}, {}, {}])
    np.testing.assert_array_equal(h.outputs(t=1.5)["y"], [1.5, 1.5, 1.5])


@pytest.mark.parametrize("block", BLOCKS)
def test_declared_feedthrough_matches_measured(block):
    h = BlockHarness(block)
    assert h.declared_feedthrough() == h.feedthrough(t=1.0) == {"y": set()}


def test_batch_equals_separate_harnesses():
    scen = [
        {"step_time_s": 0.5, "initial": 1.0, "final": 2.0},
        {"step_time_s": 1.5, "initial": -1.0, "final": 0.0},
    ]
    batched = BlockHarness(Step, scenarios=scen).simulate(2.0, dt=0.1)
    for b, s in enumerate(scen):
        alone = BlockHarness(Step, **s).simulate(2.0, dt=0.1)
        np.testing.assert_array_equal(batched["y"][:, b], alone["y"])
    cb = BlockHarness(Constant, scenarios=[{"value": [1.0, 2.0]}, {"value": [3.0, 4.0]}])
    np.testing.assert_array_equal(cb.outputs()["y"], [[1.0, 2.0], [3.0, 4.0]])


def test_parameter_errors():
    with pytest.raises(ParamError, match="unknown parameter 'step_time' of Step.*step_time_s"):
        BlockHarness(Step, step_time=1.0)
    with pytest.raises(ParamError, match="'value' of Constant expected a number"):
        BlockHarness(Constant, value="one")
    with pytest.raises(ParamError, match="'final' of Step must be finite"):
        BlockHarness(Step, final=float("nan"))
    with pytest.raises(ParamError, match="unknown parameter 'rate' of Clock"):
        BlockHarness(Clock, rate=2.0)


@pytest.mark.parametrize(
    ("block", "params"),
    [(Constant, {"value": [1.0, 2.0]}), (Constant, {"value": 3.5}),
     (Constant, {"value": [[1.0, 2.0], [3.0, 4.0]]}), (Step, {"step_time_s": 0.5}), (Clock, {})],
)
@pytest.mark.parametrize("t", [0.0, 1.0])
def test_kernels_compile_with_numba(block, params, t, check_numba):
    check_numba(block, params, {}, t=t)


@pytest.mark.parametrize(
    ("block", "scenarios"),
    [
        (Constant, [{"value": [1.0, 2.0]}, {"value": [3.0, -4.0]}, {"value": [0.0, 0.5]}]),
        (Constant, [{"value": 1.0}, {"value": -2.0}, {"value": 7.5}]),
        (Step, [{"step_time_s": 0.2, "initial": 1.0, "final": 2.0},
                {"step_time_s": 0.8, "initial": -1.0, "final": 0.0},
                {"step_time_s": 0.5, "initial": 4.0, "final": -4.0}]),
        (Clock, [{}, {}, {}]),
    ],
)
@pytest.mark.parametrize("t", [0.0, 0.5, 1.0])
def test_vectorised_batch_equals_three_scenarios(block, scenarios, t, check_batch):
    check_batch(block, scenarios, [{}, {}, {}], t=t)


@pytest.mark.parametrize("block", BLOCKS)
def test_docstring_example_builds(block):
    """The one-line YAML Example names the block and its parameters resolve."""
    example = block.__doc__.split("Example")[-1].split("``")[1]
    ((_, spec),) = yaml.safe_load(example).items()
    assert spec["type"] == block.__name__
    BlockHarness(block, **spec["params"])
