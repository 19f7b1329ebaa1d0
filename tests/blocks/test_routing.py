"""Mux and Demux in isolation."""

import numpy as np
import pytest
import yaml

from acsflow.blocks.routing import BLOCKS, Demux, Mux
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError

POINT = {Mux: {"a": 1.0, "b": -2.0, "c": 0.5}, Demux: {"u": [1.0, -2.0, 0.5]}}


def test_mux_stacks_in_order():
    y = BlockHarness(Mux).outputs(a=1.0, b=2.0, c=3.0)["y"]
    assert y.shape == (3,)
    np.testing.assert_array_equal(y, [1.0, 2.0, 3.0])


def test_demux_splits_in_order():
    out = BlockHarness(Demux).outputs(u=[4.0, 5.0, 6.0])
    assert out == {"x": 4.0, "y": 5.0, "z": 6.0}
    assert all(np.shape(v) == () for v in out.values())


def test_demux_undoes_mux_over_time():
    mux = BlockHarness(Mux).simulate(1.0, 0.1, a=np.sin, b=np.cos, c=lambda t: t)
    t = mux["time"]
    np.testing.assert_array_equal(mux["y"], np.stack([np.sin(t), np.cos(t), t], axis=1))
    back = BlockHarness(Demux).outputs(u=mux["y"][7])
    assert (back["x"], back["y"], back["z"]) == (np.sin(t[7]), np.cos(t[7]), t[7])


def test_demux_rejects_a_wrong_width():
    with pytest.raises(ValueError):
        BlockHarness(Demux).outputs(u=[1.0, 2.0])


def test_inputs_must_be_exactly_the_ports():
    with pytest.raises(ValueError, match=r"inputs must be exactly \['a', 'b', 'c'\]"):
        BlockHarness(Mux).outputs(a=1.0, b=2.0)


def test_no_parameters():
    for block in BLOCKS:
        with pytest.raises(ParamError, match=f"unknown parameter 'n' of {block.__name__}"):
            BlockHarness(block, n=3)


@pytest.mark.parametrize("block", BLOCKS)
def test_declared_feedthrough_matches_measured(block):
    h = BlockHarness(block)
    assert h.declared_feedthrough() == h.feedthrough(**POINT[block])


def test_batch_equals_separate_harnesses():
    u = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    got = BlockHarness(Demux, scenarios=[{}, {}]).outputs(u=u)
    for b in range(2):
        assert {k: v[b] for k, v in got.items()} == BlockHarness(Demux).outputs(u=u[b])
    got = BlockHarness(Mux, scenarios=[{}, {}]).outputs(a=u[:, 0], b=u[:, 1], c=u[:, 2])["y"]
    np.testing.assert_array_equal(got, u)


@pytest.mark.parametrize("block", BLOCKS)
def test_kernels_compile_with_numba(block, check_numba):
    check_numba(block, {}, POINT[block])


THREE = {
    Mux: [{"a": 1.0, "b": -2.0, "c": 0.5}, {"a": 3.0, "b": 4.0, "c": 5.0},
          {"a": -0.25, "b": 0.0, "c": 9.0}],
    Demux: [{"u": [1.0, -2.0, 0.5]}, {"u": [3.0, 4.0, 5.0]}, {"u": [-0.25, 0.0, 9.0]}],
}


@pytest.mark.parametrize("block", BLOCKS)
def test_vectorised_batch_equals_three_scenarios(block, check_batch):
    got = check_batch(block, [{}, {}, {}], THREE[block])
    if block is Mux:
        assert got["y"].shape == (3, 3)
        np.testing.assert_array_equal(got["y"], [[1.0, -2.0, 0.5], [3.0, 4.0, 5.0],
                                                 [-0.25, 0.0, 9.0]])


@pytest.mark.parametrize("block", BLOCKS)
def test_docstring_example_builds(block):
    """The one-line YAML Example names the block and its parameters resolve."""
    example = block.__doc__.split("Example")[-1].split("``")[1]
    ((_, spec),) = yaml.safe_load(example).items()
    assert spec["type"] == block.__name__
    BlockHarness(block, **spec["params"])
