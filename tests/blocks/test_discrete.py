"""ZeroOrderHold, UnitDelay and DiscreteDerivative in isolation.

Tick semantics: at each sample hit t_k = k·period_s the runtime calls output(t_k, x_k, u_k)
and then x_{k+1} = update(t_k, x_k, u_k); between hits the outputs are held.
"""

import numpy as np
import pytest
import yaml

from acsflow.blocks.discrete import BLOCKS, DiscreteDerivative, UnitDelay, ZeroOrderHold
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError

DT, PERIOD = 0.01, 0.1
EVERY = 10  # base steps per sample


def hit_times(t):
    """The time of the latest sample hit at or before each t."""
    return np.floor(np.round(t / PERIOD, 9)) * PERIOD


def test_period_is_the_rate():
    for block in BLOCKS:
        assert block.rate.kind == "discrete" and block.rate.period == "period_s"
        assert block.period_s({"period_s": 0.25, "x0": 0.0, "u0": 0.0}) == 0.25


# ----- ZeroOrderHold -----


def test_zero_order_hold_samples_and_holds():
    r = BlockHarness(ZeroOrderHold, period_s=PERIOD).simulate(1.0, dt=DT, u=np.sin)
    np.testing.assert_allclose(r["y"], np.sin(hit_times(r["time"])), rtol=0, atol=1e-15)
    assert r["y"][0] == 0.0 and r["y"][EVERY] == np.sin(PERIOD)  # y = u at the hit itself
    assert np.all(r["y"][1:EVERY] == 0.0)


def test_zero_order_hold_kernels_and_vectors():
    h = BlockHarness(ZeroOrderHold, period_s=0.5)
    assert h.initial_state().shape == (0,)
    np.testing.assert_array_equal(h.outputs(u=[1.0, -2.0])["y"], [1.0, -2.0])
    assert h.update(u=[1.0, -2.0]).shape == (0,)


# ----- UnitDelay -----


def test_unit_delay_tick_semantics():
    h = BlockHarness(UnitDelay, period_s=PERIOD, x0=7.0)
    x = h.initial_state()
    assert x == pytest.approx([7.0])
    assert h.outputs(x=x, u=1.0)["y"] == 7.0  # y[0] = x0, not u[0]
    x = h.update(x=x, u=1.0)
    assert h.outputs(x=x, u=2.0)["y"] == 1.0  # y[1] = u[0]
    x = h.update(x=x, u=2.0)
    assert h.outputs(x=x, u=3.0)["y"] == 2.0


def test_unit_delay_over_time_is_one_sample_late():
    r = BlockHarness(UnitDelay, period_s=PERIOD, x0=-1.0).simulate(1.0, dt=DT, u=lambda t: t)
    k = np.round(hit_times(r["time"]) / PERIOD)
    want = np.where(k == 0, -1.0, (k - 1) * PERIOD)
    np.testing.assert_allclose(r["y"], want, rtol=0, atol=1e-12)


def test_unit_delay_vector():
    h = BlockHarness(UnitDelay, period_s=1.0, x0=[1.0, 2.0, 3.0])
    np.testing.assert_array_equal(h.outputs(u=[0.0, 0.0, 0.0])["y"], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(h.update(u=[4.0, 5.0, 6.0]), [4.0, 5.0, 6.0])


# ----- DiscreteDerivative -----


def test_discrete_derivative_backward_difference():
    r = BlockHarness(DiscreteDerivative, period_s=PERIOD, u0=0.0).simulate(
        1.0, dt=DT, u=lambda t: t**2
    )
    tk = hit_times(r["time"])
    prev = np.maximum(tk - PERIOD, 0.0) ** 2  # u[-1] = u0 = 0 = u(0)
    np.testing.assert_allclose(r["y"], (tk**2 - prev) / PERIOD, rtol=0, atol=1e-10)
    # for t^2 the backward difference is exactly 2t - period between hits k >= 1
    assert r["y"][5 * EVERY] == pytest.approx(2 * 0.5 - PERIOD)


def test_discrete_derivative_first_sample_uses_u0():
    h = BlockHarness(DiscreteDerivative, period_s=0.5, u0=1.0)
    assert h.outputs(u=3.0)["y"] == pytest.approx(4.0)  # (3 - 1)/0.5
    x = h.update(u=3.0)
    assert x == pytest.approx([3.0])
    assert h.outputs(x=x, u=2.0)["y"] == pytest.approx(-2.0)


def test_discrete_derivative_of_a_ramp_is_its_slope():
    r = BlockHarness(DiscreteDerivative, period_s=0.2, u0=[-0.6, 0.2]).simulate(
        2.0, dt=0.05, u=lambda t: [3.0 * t, -t]
    )
    np.testing.assert_allclose(r["y"], np.tile([3.0, -1.0], (r["y"].shape[0], 1)), atol=1e-12)


# ----- generic -----


@pytest.mark.parametrize("block", BLOCKS)
@pytest.mark.parametrize("period", [0.0, -0.1, float("nan")])
def test_rejects_bad_period(block, period):
    with pytest.raises(ParamError, match=f"parameter 'period_s' of {block.__name__} must be"):
        BlockHarness(block, period_s=period)


@pytest.mark.parametrize("block", BLOCKS)
def test_period_is_required(block):
    with pytest.raises(ParamError, match=f"missing parameter 'period_s' of {block.__name__}"):
        BlockHarness(block)
    with pytest.raises(ParamError, match="did you mean 'period_s'"):
        BlockHarness(block, period_s=0.1, period=0.1)


@pytest.mark.parametrize("block", BLOCKS)
def test_declared_feedthrough_matches_measured(block):
    h = BlockHarness(block, period_s=0.1)
    assert h.declared_feedthrough() == h.feedthrough(x=h.initial_state(), u=0.4)


def test_batch_equals_separate_harnesses():
    for block, scen in [
        (UnitDelay, [{"period_s": 0.1, "x0": 1.0}, {"period_s": 0.1, "x0": -2.0}]),
        (DiscreteDerivative, [{"period_s": 0.1, "u0": 0.0}, {"period_s": 0.2, "u0": 1.0}]),
        (ZeroOrderHold, [{"period_s": 0.1}, {"period_s": 0.1}]),
    ]:
        h = BlockHarness(block, scenarios=scen)
        x, u = h.initial_state(), np.array([0.7, 0.7])
        y, nxt = h.outputs(x=x, u=u)["y"], h.update(x=x, u=u)
        for b, s in enumerate(scen):
            alone = BlockHarness(block, **s)
            np.testing.assert_array_equal(y[b], alone.outputs(u=0.7)["y"])
            np.testing.assert_array_equal(nxt[b], alone.update(u=0.7))


@pytest.mark.parametrize("block", BLOCKS)
@pytest.mark.parametrize(
    ("start", "u"),
    [(0.5, -3.0), ([0.5, -1.0], [1.0, -3.0]),
     ([[0.5, -1.0], [2.0, 0.0]], [[1.0, 2.0], [3.0, 4.0]])],
    ids=["scalar", "vector", "matrix"],
)
def test_kernels_compile_with_numba(block, start, u, check_numba):
    key = {UnitDelay: "x0", DiscreteDerivative: "u0"}.get(block)
    params = {"period_s": 0.2, **({key: start} if key else {})}
    check_numba(block, params, {"u": u})


THREE = {  # three different parameter sets and inputs per block
    UnitDelay: [{"period_s": 0.1, "x0": 1.0}, {"period_s": 0.1, "x0": -2.0},
                {"period_s": 0.3, "x0": 0.5}],
    DiscreteDerivative: [{"period_s": 0.1, "u0": 0.0}, {"period_s": 0.2, "u0": 1.0},
                         {"period_s": 0.5, "u0": -2.0}],
    ZeroOrderHold: [{"period_s": 0.1}, {"period_s": 0.2}, {"period_s": 0.5}],
}


@pytest.mark.parametrize("block", BLOCKS)
def test_batch_equals_three_scenarios(block, check_batch):
    inputs = [{"u": 0.7}, {"u": -1.5}, {"u": 4.0}]
    check_batch(block, THREE[block], inputs)
    key = {UnitDelay: "x0", DiscreteDerivative: "u0"}.get(block)
    if key:  # vector ports too
        scen = [dict(s, **{key: [float(b), -1.0]}) for b, s in enumerate(THREE[block])]
        check_batch(block, scen, [{"u": [0.7, 1.0]}, {"u": [-1.5, 2.0]}, {"u": [4.0, 0.0]}])


def test_derivative_over_time_batch_equals_three_scenarios():
    scen = [dict(s, period_s=0.1) for s in THREE[DiscreteDerivative]]  # one rate per batch
    batched = BlockHarness(DiscreteDerivative, scenarios=scen).simulate(
        1.0, dt=DT, u=lambda t: [t**2, np.sin(t), -t])
    for b, s in enumerate(scen):
        alone = BlockHarness(DiscreteDerivative, **s).simulate(
            1.0, dt=DT, u=lambda t, b=b: [t**2, np.sin(t), -t][b])
        np.testing.assert_array_equal(batched["y"][:, b], alone["y"])


@pytest.mark.parametrize("block", BLOCKS)
def test_docstring_example_builds(block):
    """The one-line YAML Example names the block and its parameters resolve."""
    example = block.__doc__.split("Example")[-1].split("``")[1]
    ((_, spec),) = yaml.safe_load(example).items()
    assert spec["type"] == block.__name__
    BlockHarness(block, **spec["params"])
