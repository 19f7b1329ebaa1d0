"""Gain, Sum, Product and Saturation in isolation."""

import numpy as np
import pytest
import yaml

from acsflow.blocks.math import BLOCKS, Gain, Product, Saturation, Sum
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError

INPUTS = {  # a generic operating point per block, for the feedthrough and numba checks
    Gain: {"u": [0.3, -1.2, 2.0]},
    Sum: {"a": [0.3, -1.2], "b": [1.5, 0.25]},
    Product: {"a": [0.3, -1.2], "b": [1.5, 0.25]},
    Saturation: {"u": [0.3, -0.9, 0.8]},  # inside the limits, where y moves with u
}


def test_gain_scalar_and_vector():
    assert BlockHarness(Gain, k=2.0).outputs(u=3.0)["y"] == 6.0
    np.testing.assert_array_equal(
        BlockHarness(Gain, k=-0.5).outputs(u=[[1.0, 2.0], [4.0, 8.0]])["y"],
        [[-0.5, -1.0], [-2.0, -4.0]],
    )


def test_sum_signs():
    assert BlockHarness(Sum).outputs(a=1.0, b=2.0)["y"] == 3.0
    h = BlockHarness(Sum, sign_a=1.0, sign_b=-1.0)
    np.testing.assert_array_equal(h.outputs(a=[5.0, 1.0], b=[2.0, 3.0])["y"], [3.0, -2.0])
    assert BlockHarness(Sum, sign_a=-2.0, sign_b=0.5).outputs(a=1.0, b=4.0)["y"] == 0.0


def test_sum_b_takes_the_shape_of_a():
    h = BlockHarness(Sum)
    assert h.input_shapes({"a": np.zeros((2, 3)), "b": 0.0}) == {"a": (2, 3), "b": (2, 3)}
    np.testing.assert_array_equal(h.outputs(a=np.ones((2, 3)), b=1.0)["y"], np.full((2, 3), 2.0))
    assert Sum.outputs[0].unit == "like:a"
    assert Sum.inputs[0].unit is None and Sum.inputs[1].unit == "like:a"  # b in a's unit


def test_product_elementwise():
    h = BlockHarness(Product)
    assert h.outputs(a=3.0, b=-2.0)["y"] == -6.0
    np.testing.assert_array_equal(h.outputs(a=[1.0, 2.0, 3.0], b=[4.0, 5.0, 6.0])["y"], [4, 10, 18])


def test_saturation_clips():
    h = BlockHarness(Saturation, lower=-0.5, upper=2.0)
    u = np.array([-3.0, -0.5, 0.0, 1.9, 2.0, 7.0])
    np.testing.assert_array_equal(h.outputs(u=u)["y"], np.clip(u, -0.5, 2.0))
    assert BlockHarness(Saturation, lower=1.0, upper=1.0).outputs(u=-4.0)["y"] == 1.0


def test_saturation_feedthrough_vanishes_when_saturated():
    h = BlockHarness(Saturation, lower=-1.0, upper=1.0)
    assert h.feedthrough(u=50.0) == {"y": set()}  # flat region: perturbations do not show
    assert h.declared_feedthrough() == {"y": {"u"}}


def test_parameter_errors():
    with pytest.raises(ParamError, match="lower must be <= upper, got lower=2 > upper=1"):
        BlockHarness(Saturation, lower=2.0, upper=1.0)
    with pytest.raises(ParamError, match="unknown parameter 'signs' of Sum"):
        BlockHarness(Sum, signs="+-")
    with pytest.raises(ParamError, match="unknown parameter 'gain' of Gain"):
        BlockHarness(Gain, gain=2.0)
    with pytest.raises(ParamError, match="'k' of Gain expected a number, got the string"):
        BlockHarness(Gain, k="2")
    with pytest.raises(ParamError, match="'sign_b' of Sum expected a single float"):
        BlockHarness(Sum, sign_b=[1.0, -1.0])


@pytest.mark.parametrize("block", BLOCKS)
def test_declared_feedthrough_matches_measured(block):
    h = BlockHarness(block)
    assert h.declared_feedthrough() == h.feedthrough(**INPUTS[block])


def test_batch_equals_separate_harnesses():
    scen = [{"lower": -1.0, "upper": 1.0}, {"lower": 0.0, "upper": 0.5}, {"lower": -3, "upper": 3}]
    u = np.array([[-2.0, 0.2], [0.7, 0.2], [-2.0, 4.0]])
    got = BlockHarness(Saturation, scenarios=scen).outputs(u=u)["y"]
    for b, s in enumerate(scen):
        np.testing.assert_array_equal(got[b], BlockHarness(Saturation, **s).outputs(u=u[b])["y"])
    scen = [{"sign_a": 1.0, "sign_b": -1.0}, {"sign_a": 2.0, "sign_b": 3.0}]
    a, b_ = np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([[0.5, 0.5], [1.0, -1.0]])
    got = BlockHarness(Sum, scenarios=scen).outputs(a=a, b=b_)["y"]
    for b, s in enumerate(scen):
        np.testing.assert_array_equal(got[b], BlockHarness(Sum, **s).outputs(a=a[b], b=b_[b])["y"])
    got = BlockHarness(Gain, scenarios=[{"k": 2.0}, {"k": -1.0}]).outputs(u=[[1.0], [1.0]])["y"]
    np.testing.assert_array_equal(got, [[2.0], [-1.0]])


def test_kernels_return_new_arrays():
    h = BlockHarness(Product)
    a, b = np.array([1.0, 2.0]), np.array([3.0, 4.0])
    h.outputs(a=a, b=b)["y"][:] = 0.0
    np.testing.assert_array_equal(a, [1.0, 2.0])
    np.testing.assert_array_equal(b, [3.0, 4.0])


SCALAR_INPUTS = {  # the same, with scalar ports (floats in the compiled backend)
    Gain: {"u": -1.2},
    Sum: {"a": 0.3, "b": 1.5},
    Product: {"a": 0.3, "b": -1.5},
    Saturation: {"u": 2.5},  # clipped
}

PARAMS = {Gain: {"k": -2.5}, Sum: {"sign_a": 1.0, "sign_b": -1.0}, Product: {},
          Saturation: {"lower": -0.5, "upper": 0.75}}


@pytest.mark.parametrize("block", BLOCKS)
@pytest.mark.parametrize("inputs", [INPUTS, SCALAR_INPUTS], ids=["vector", "scalar"])
def test_kernels_compile_with_numba(block, inputs, check_numba):
    check_numba(block, PARAMS[block], inputs[block])


def test_saturation_compiles_below_inside_and_above(check_numba):
    for u in (-3.0, 0.1, 3.0, [-3.0, 0.1, 3.0]):
        check_numba(Saturation, PARAMS[Saturation], {"u": u})


THREE = {  # three different parameter sets and inputs per block
    Gain: ([{"k": 2.0}, {"k": -0.5}, {"k": 0.0}],
           [{"u": [1.0, 2.0]}, {"u": [-3.0, 4.0]}, {"u": [5.0, 6.0]}]),
    Sum: ([{"sign_a": 1.0, "sign_b": -1.0}, {"sign_a": 2.0, "sign_b": 3.0}, {}],
          [{"a": 1.0, "b": 0.5}, {"a": -2.0, "b": 4.0}, {"a": 0.25, "b": 0.75}]),
    Product: ([{}, {}, {}],
              [{"a": [1.0, 2.0, 3.0], "b": [4.0, 5.0, 6.0]}, {"a": [0.5, -1.0, 0.0],
               "b": [2.0, 2.0, 2.0]}, {"a": [-1.0, -2.0, 3.0], "b": [1.0, 0.0, -3.0]}]),
    Saturation: ([{"lower": -1.0, "upper": 1.0}, {"lower": 0.0, "upper": 0.5},
                  {"lower": -3.0, "upper": 3.0}],
                 [{"u": [[-2.0, 0.2], [0.7, 5.0]]}, {"u": [[0.7, 0.2], [-0.1, 0.6]]},
                  {"u": [[-2.0, 4.0], [2.9, -3.5]]}]),
}


@pytest.mark.parametrize("block", BLOCKS)
def test_vectorised_batch_equals_three_scenarios(block, check_batch):
    scenarios, inputs = THREE[block]
    check_batch(block, scenarios, inputs)


@pytest.mark.parametrize("block", BLOCKS)
def test_docstring_example_builds(block):
    """The one-line YAML Example names the block and its parameters resolve."""
    example = block.__doc__.split("Example")[-1].split("``")[1]
    ((_, spec),) = yaml.safe_load(example).items()
    assert spec["type"] == block.__name__
    BlockHarness(block, **spec["params"])
