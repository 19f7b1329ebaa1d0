"""Tests of the array geometry and routing blocks (blocks/array.py)."""

from __future__ import annotations

import numpy as np
import pytest
from kernel_checks import check_batched, check_numba_scalar

from acsflow.blocks.array import ArrayProjection, Demux4, Mux4, project
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError

S = 1.0 / np.sqrt(3.0)
SKEW = [[1.0, 0.0, 0.0, S], [0.0, 1.0, 0.0, S], [0.0, 0.0, 1.0, S]]


def test_projection_is_g_times_u_and_the_identity_exactly():
    rng = np.random.default_rng(3)
    u = rng.normal(size=4)
    h = BlockHarness(ArrayProjection, axes=SKEW)
    np.testing.assert_allclose(h.outputs(u=u)["y"], np.asarray(SKEW) @ u, rtol=1e-15)
    v = rng.normal(size=3) * 10.0 ** rng.integers(-20, 20, size=3)
    assert np.array_equal(BlockHarness(ArrayProjection).outputs(u=v)["y"], v)  # bit for bit
    assert h.feedthrough(u=u) == h.declared_feedthrough() == {"y": {"u"}}


@pytest.mark.parametrize("bad", [[[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
                                                           [0.0, 0.0, 1.1]], [1.0, 0.0, 0.0]])
def test_axes_must_be_3xn_unit_columns(bad):
    with pytest.raises(ParamError, match="axes"):
        BlockHarness(ArrayProjection, axes=bad)


def test_mux4_demux4_round_trip():
    y = BlockHarness(Mux4).outputs(a=1.0, b=-2.0, c=3.5, d=0.25)["y"]
    assert y.tolist() == [1.0, -2.0, 3.5, 0.25]
    out = BlockHarness(Demux4).outputs(u=y)
    assert [out[k] for k in "abcd"] == [1.0, -2.0, 3.5, 0.25]


def test_kernels_compile_with_numba(numba_ops):
    check_numba_scalar(ArrayProjection, {"axes": SKEW}, u=[0.1, -0.2, 0.3, 0.4])
    check_numba_scalar(Mux4, a=1.0, b=2.0, c=3.0, d=4.0)
    check_numba_scalar(Demux4, u=[1.0, 2.0, 3.0, 4.0])
    assert np.array_equal(project(np.eye(3), np.array([1.0, 2.0, 3.0])), [1.0, 2.0, 3.0])


def test_batched_equals_per_scenario():
    check_batched(ArrayProjection, [{"params": {"axes": SKEW}, "inputs": {"u": [1, 2, 3, 4]}},
                                    {"params": {"axes": SKEW}, "inputs": {"u": [0, 1, 0, -4]}}])
    check_batched(Mux4, [{"inputs": dict(a=1.0, b=2.0, c=3.0, d=4.0)},
                         {"inputs": dict(a=-1.0, b=0.0, c=5.0, d=4.0)}])
