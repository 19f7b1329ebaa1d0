"""Integrator, FirstOrderLag, StateSpace and TransferFunction in isolation.

Linear-system references come from python-control (an independent implementation): for
a constant input its ``forced_response`` is exact (matrix exponential), so the remaining
difference is the harness's RK4 error.
"""

import control
import numpy as np
import pytest
import yaml

from acsflow.blocks.continuous import (
    BLOCKS,
    FirstOrderLag,
    Integrator,
    StateSpace,
    TransferFunction,
)
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError
from acsflow.runtime.shapes import fixed_input_shapes, output_shapes

OSC = {"A": [[0.0, 1.0], [-4.0, -0.4]], "B": [0.0, 1.0], "C": [1.0, 0.0], "D": 0.0}
"""A lightly damped oscillator, SISO with scalar ports (flat B and C)."""

MIMO = {
    "A": [[-1.0, 0.5, 0.0], [0.0, -2.0, 1.0], [0.2, 0.0, -0.5]],
    "B": [[1.0, 0.0], [0.0, 2.0], [1.0, -1.0]],
    "C": [[1.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
    "D": [[0.0, 0.5], [0.1, 0.0]],
    "x0": [0.3, -0.2, 0.1],
}
"""Three states, two inputs, two outputs, with feedthrough."""


def reference(params, u, duration, dt):
    """python-control's response of (A, B, C, D) from x0 to the constant input u."""
    a = np.atleast_2d(params["A"])
    n = a.shape[0]
    sys = control.ss(
        a,
        np.reshape(params["B"], (n, -1)),
        np.reshape(params["C"], (-1, n)),
        np.atleast_2d(params["D"]).reshape(np.reshape(params["C"], (-1, n)).shape[0], -1),
    )
    t = np.arange(int(round(duration / dt)) + 1) * dt
    uu = np.tile(np.reshape(u, (-1, 1)), (1, t.size))
    x0 = params.get("x0", 0.0)
    return control.forced_response(sys, t, uu, X0=x0).outputs


# ----- Integrator -----


def test_integrator_of_a_constant_is_a_ramp():
    r = BlockHarness(Integrator, x0=1.0).simulate(10.0, dt=0.01, u=2.0)
    np.testing.assert_allclose(r["y"], 1.0 + 2.0 * r["time"], rtol=0, atol=1e-10)
    assert r["y"][-1] == pytest.approx(21.0, abs=1e-10)


def test_integrator_of_cos_is_sin_vector():
    r = BlockHarness(Integrator, x0=[0.0, 1.0]).simulate(
        5.0, dt=0.001, u=lambda t: [np.cos(t), -np.sin(t)]
    )
    np.testing.assert_allclose(r["y"][:, 0], np.sin(r["time"]), atol=1e-10)
    np.testing.assert_allclose(r["y"][:, 1], np.cos(r["time"]), atol=1e-10)


def test_integrator_kernels():
    h = BlockHarness(Integrator, x0=[1.0, 2.0])
    np.testing.assert_array_equal(h.initial_state(), [1.0, 2.0])
    np.testing.assert_array_equal(h.derivative(x=[1.0, 2.0], u=[3.0, -4.0]), [3.0, -4.0])
    np.testing.assert_array_equal(h.outputs(x=[5.0, 6.0], u=[0.0, 0.0])["y"], [5.0, 6.0])


# ----- FirstOrderLag -----


def test_first_order_lag_step_response():
    tau = 0.5
    r = BlockHarness(FirstOrderLag, tau_s=tau).simulate(5.0, dt=1e-3, u=1.0)
    np.testing.assert_allclose(r["y"], 1.0 - np.exp(-r["time"] / tau), rtol=0, atol=1e-8)


def test_first_order_lag_from_x0_vector():
    tau = 2.0
    r = BlockHarness(FirstOrderLag, tau_s=tau, x0=[1.0, -1.0]).simulate(4.0, dt=1e-3, u=[0, 3])
    e = np.exp(-r["time"] / tau)
    np.testing.assert_allclose(r["y"][:, 0], e, atol=1e-8)
    np.testing.assert_allclose(r["y"][:, 1], 3.0 - 4.0 * e, atol=1e-8)


def test_first_order_lag_derivative():
    h = BlockHarness(FirstOrderLag, tau_s=4.0)
    assert h.derivative(x=[1.0], u=3.0) == pytest.approx([0.5])


@pytest.mark.parametrize("tau", [0.0, -1.0, float("inf")])
def test_first_order_lag_rejects_bad_tau(tau):
    with pytest.raises(ParamError, match="parameter 'tau_s' of FirstOrderLag must be"):
        BlockHarness(FirstOrderLag, tau_s=tau)


# ----- StateSpace -----


def test_state_space_siso_step_matches_python_control():
    r = BlockHarness(StateSpace, **OSC).simulate(10.0, dt=1e-2, u=1.0)  # RK4: error ~1e-9
    assert r["y"].shape == (1001,)
    np.testing.assert_allclose(r["y"], reference(OSC, 1.0, 10.0, 1e-2), atol=1e-6)


def test_state_space_mimo_with_x0_matches_python_control():
    u = [1.0, -0.5]
    r = BlockHarness(StateSpace, **MIMO).simulate(8.0, dt=1e-2, u=u)
    assert r["y"].shape == (801, 2) and r["state"].shape == (801, 3)
    np.testing.assert_allclose(r["y"], reference(MIMO, u, 8.0, 1e-2).T, atol=1e-6)


def test_state_space_port_shapes_follow_the_matrices():
    # "cols:B" and "rows:C": vectors for matrices, scalars for flat B and C.
    values = BlockHarness(StateSpace, **MIMO).values[0]
    assert fixed_input_shapes(StateSpace, values) == {"u": (2,)}
    assert output_shapes(StateSpace, values, {}) == {"y": (2,)}
    values = BlockHarness(StateSpace, **OSC).values[0]
    assert fixed_input_shapes(StateSpace, values) == {"u": ()}
    assert output_shapes(StateSpace, values, {}) == {"y": ()}
    one = {"A": [[-1.0]], "B": [[1.0]], "C": [[2.0]], "D": [[0.0]]}
    values = BlockHarness(StateSpace, **one).values[0]
    assert fixed_input_shapes(StateSpace, values) == {"u": (1,)}
    assert StateSpace.state_size(values) == 1 and StateSpace.state_size(MIMO) == 3


def test_state_space_scalar_matrices_for_one_state():
    h = BlockHarness(StateSpace, A=-2.0, B=1.0, C=3.0, D=0.5, x0=1.0)
    assert h.initial_state() == pytest.approx([1.0])
    assert h.derivative(u=4.0) == pytest.approx([-2.0 + 4.0])
    assert h.outputs(u=4.0)["y"] == pytest.approx(3.0 + 2.0)


def test_state_space_feedthrough_follows_d():
    h = BlockHarness(StateSpace, **OSC)
    assert h.declared_feedthrough() == h.feedthrough(x=[0.1, 0.2], u=1.0) == {"y": set()}
    h = BlockHarness(StateSpace, **MIMO)
    assert h.declared_feedthrough() == h.feedthrough(u=[1.0, 2.0]) == {"y": {"u"}}


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"A": [[1.0, 2.0]]}, r"A must be a square \(n, n\) matrix, got shape \(1, 2\)"),
        ({"B": [1.0, 2.0, 3.0]}, r"B must be \(2, m\)"),
        ({"C": [[1.0, 0.0, 0.0]]}, r"C must be \(p, 2\)"),
        ({"D": [[0.0, 0.0]]}, r"D must be \(1, 1\) to match B and C, got \(1, 2\)"),
        ({"x0": [0.0, 0.0, 0.0]}, r"x0 must be a number or a list of 2"),
    ],
)
def test_state_space_rejects_inconsistent_matrices(change, match):
    with pytest.raises(ParamError, match="parameters of StateSpace: " + match):
        BlockHarness(StateSpace, **{**OSC, **change})


def test_state_space_requires_its_matrices():
    with pytest.raises(ParamError, match="missing parameter 'D' of StateSpace"):
        BlockHarness(StateSpace, A=OSC["A"], B=OSC["B"], C=OSC["C"])
    with pytest.raises(ParamError, match="unknown parameter 'E' of StateSpace"):
        BlockHarness(StateSpace, **OSC, E=1.0)


def test_state_space_batch_equals_separate_harnesses():
    scen = [
        dict(OSC, x0=[1.0, 0.0]),
        dict(OSC, A=[[0.0, 1.0], [-1.0, -1.0]], D=0.2, x0=[0.0, -1.0]),
        dict(OSC, A=[[-3.0, 0.0], [0.0, -0.1]], C=[2.0, -1.0], x0=[0.5, 0.5]),
    ]
    batched = BlockHarness(StateSpace, scenarios=scen).simulate(3.0, dt=1e-2, u=1.0)
    assert batched["y"].shape == (301, 3)
    for b, s in enumerate(scen):
        alone = BlockHarness(StateSpace, **s).simulate(3.0, dt=1e-2, u=1.0)
        np.testing.assert_allclose(batched["y"][:, b], alone["y"], rtol=0, atol=1e-14)
        np.testing.assert_allclose(batched["state"][:, b], alone["state"], rtol=0, atol=1e-14)


# ----- TransferFunction -----


@pytest.mark.parametrize(
    ("num", "den"),
    [([1.0], [1.0, 1.0]), ([4.0], [1.0, 0.4, 4.0]), ([1.0, 2.0, 1.0], [2.0, 3.0, 4.0, 5.0])],
)
def test_transfer_function_step_matches_python_control(num, den):
    r = BlockHarness(TransferFunction, num=num, den=den).simulate(10.0, dt=1e-2, u=1.0)
    ref = control.step_response(control.tf(num, den), r["time"]).outputs
    np.testing.assert_allclose(r["y"], ref, atol=1e-6)


def test_transfer_function_biproper_has_feedthrough():
    num, den = [1.0, 2.0], [1.0, 3.0]  # (s + 2)/(s + 3) = 1 - 1/(s + 3)
    h = BlockHarness(TransferFunction, num=num, den=den)
    assert h.outputs(u=1.0)["y"] == pytest.approx(1.0)  # y(0+) = D u
    assert h.declared_feedthrough() == h.feedthrough(x=[0.5], u=1.0) == {"y": {"u"}}
    r = h.simulate(5.0, dt=1e-3, u=1.0)
    np.testing.assert_allclose(r["y"], 2 / 3 + (1 / 3) * np.exp(-3 * r["time"]), atol=1e-9)


def test_transfer_function_strictly_proper_has_no_feedthrough():
    h = BlockHarness(TransferFunction, num=[0.0, 0.0, 1.0], den=[1.0, 1.0, 1.0])
    assert h.initial_state().shape == (2,)
    assert h.declared_feedthrough() == h.feedthrough(x=[0.5, -1.0], u=1.0) == {"y": set()}


def test_transfer_function_pure_gain_has_no_state():
    h = BlockHarness(TransferFunction, num=[3.0], den=[2.0])
    assert h.initial_state().shape == (0,)
    assert h.outputs(u=4.0)["y"] == pytest.approx(6.0)


def test_transfer_function_matches_equivalent_state_space():
    num, den = [1.0, 0.5], [1.0, 2.0, 5.0]  # any realisation has the same input-output map
    ss = control.tf2ss(num, den)
    mats = {"A": ss.A, "B": ss.B, "C": ss.C, "D": ss.D}
    u = lambda t: np.sin(3 * t)  # noqa: E731
    r_tf = BlockHarness(TransferFunction, num=num, den=den).simulate(4.0, dt=1e-2, u=u)
    r_ss = BlockHarness(StateSpace, **mats).simulate(4.0, dt=1e-2, u=lambda t: [u(t)])
    np.testing.assert_allclose(r_tf["y"], r_ss["y"][:, 0], atol=1e-12)


@pytest.mark.parametrize(
    ("num", "den", "match"),
    [
        ([1.0, 0.0, 0.0], [1.0, 1.0], r"improper \(numerator degree 2 > denominator degree 1\)"),
        ([1.0], [0.0, 1.0], r"den\[0\] \(the highest power of s\) must be non-zero"),
        ([[1.0]], [1.0, 1.0], "flat lists of coefficients"),
    ],
)
def test_transfer_function_rejects_bad_coefficients(num, den, match):
    with pytest.raises(ParamError, match="parameters of TransferFunction: .*" + match):
        BlockHarness(TransferFunction, num=num, den=den)


def test_transfer_function_batch_equals_separate_harnesses():
    scen = [{"num": [1.0, 0.0], "den": [1.0, 1.0]}, {"num": [0.0, 2.0], "den": [0.5, 1.0]}]
    batched = BlockHarness(TransferFunction, scenarios=scen).simulate(2.0, dt=1e-2, u=1.0)
    for b, s in enumerate(scen):
        alone = BlockHarness(TransferFunction, **s).simulate(2.0, dt=1e-2, u=1.0)
        np.testing.assert_allclose(batched["y"][:, b], alone["y"], rtol=0, atol=1e-14)
    h = BlockHarness(TransferFunction, scenarios=scen)
    assert h.declared_feedthrough() == {"y": {"u"}}  # the union over the scenarios


# ----- generic -----

OPERATING = {
    Integrator: ({"x0": [0.1, 0.2]}, {"x": [1.0, 2.0], "u": [0.5, -0.5]}),
    FirstOrderLag: ({"tau_s": 0.3}, {"x": [1.0], "u": 2.0}),
    StateSpace: (MIMO, {"x": [1.0, 2.0, 3.0], "u": [0.5, -0.5]}),
    TransferFunction: ({"num": [1.0, 1.0], "den": [1.0, 4.0]}, {"x": [0.7], "u": 2.0}),
}


@pytest.mark.parametrize("block", BLOCKS)
def test_declared_feedthrough_matches_measured(block):
    params, point = OPERATING[block]
    h = BlockHarness(block, **params)
    assert h.declared_feedthrough() == h.feedthrough(**point)


@pytest.mark.parametrize("block", [Integrator, FirstOrderLag])
@pytest.mark.parametrize(
    ("x0", "x", "u"),
    [(0.1, [1.0], 2.0), ([0.1, 0.2], [1.0, 2.0], [0.5, -0.5]),
     ([[0.1, 0.2], [0.3, 0.4]], [1.0, 2.0, 3.0, 4.0], [[0.5, -0.5], [1.5, 2.5]])],
    ids=["scalar", "vector", "matrix"],
)
def test_kernels_compile_with_numba(block, x0, x, u, check_numba):
    params = {"x0": x0} if block is Integrator else {"x0": x0, "tau_s": 0.3}
    check_numba(block, params, {"u": u}, x=x)


def test_matrix_blocks_are_marked_interpreted():
    assert not StateSpace.compiled and not TransferFunction.compiled
    assert not StateSpace.vectorized and not TransferFunction.vectorized
    assert Integrator.vectorized and FirstOrderLag.vectorized


THREE = {  # three different parameter sets, states and inputs per block
    Integrator: ([{"x0": [0.1, 0.2]}, {"x0": [-1.0, 0.0]}, {"x0": [3.0, 4.0]}],
                 [[1.0, 2.0], [0.5, -0.5], [0.0, 9.0]],
                 [{"u": [0.5, -0.5]}, {"u": [2.0, 1.0]}, {"u": [-3.0, 0.0]}]),
    FirstOrderLag: ([{"tau_s": 0.3}, {"tau_s": 2.0, "x0": 1.0}, {"tau_s": 0.05, "x0": -1.0}],
                    [[1.0], [0.0], [-2.5]], [{"u": 2.0}, {"u": -1.0}, {"u": 0.5}]),
    StateSpace: ([dict(OSC, x0=[1.0, 0.0]),
                  dict(OSC, A=[[0.0, 1.0], [-1.0, -1.0]], D=0.2, x0=[0.0, -1.0]),
                  dict(OSC, A=[[-3.0, 0.0], [0.0, -0.1]], C=[2.0, -1.0], x0=[0.5, 0.5])],
                 [[1.0, 0.5], [0.2, -0.3], [-1.0, 2.0]], [{"u": 1.0}, {"u": -0.5}, {"u": 2.0}]),
    TransferFunction: ([{"num": [1.0, 0.0], "den": [1.0, 1.0]},
                        {"num": [0.0, 2.0], "den": [0.5, 1.0]},
                        {"num": [3.0, 1.0], "den": [2.0, 4.0]}],
                       [[0.7], [-0.2], [1.5]], [{"u": 2.0}, {"u": -1.0}, {"u": 0.25}]),
}


@pytest.mark.parametrize("block", BLOCKS)
def test_batch_equals_three_scenarios(block, check_batch):
    scenarios, x, inputs = THREE[block]
    check_batch(block, scenarios, inputs, x=x)


def test_vector_lag_batch_equals_three_scenarios(check_batch):
    scen = [{"tau_s": 0.5, "x0": [1.0, 2.0, 3.0]}, {"tau_s": 1.5, "x0": [0.0, 0.0, 0.0]},
            {"tau_s": 0.1, "x0": [-1.0, 1.0, 0.5]}]
    check_batch(FirstOrderLag, scen, [{"u": [1.0, 0.0, -1.0]}, {"u": [2.0, 2.0, 2.0]},
                                      {"u": [0.0, 0.5, 0.25]}])
    mimo = [MIMO, dict(MIMO, x0=[1.0, 0.0, 0.0]), dict(MIMO, D=[[1.0, 0.0], [0.0, 1.0]])]
    check_batch(StateSpace, mimo, [{"u": [1.0, -0.5]}, {"u": [0.0, 2.0]}, {"u": [3.0, 1.0]}])


def test_lag_over_time_batch_equals_three_scenarios():
    scen = [{"tau_s": 0.2, "x0": 1.0}, {"tau_s": 0.7, "x0": -1.0}, {"tau_s": 3.0, "x0": 0.0}]
    u = lambda t: [np.sin(t), 1.0, -t]  # noqa: E731
    batched = BlockHarness(FirstOrderLag, scenarios=scen).simulate(2.0, dt=1e-2, u=u)
    for b, s in enumerate(scen):
        alone = BlockHarness(FirstOrderLag, **s).simulate(2.0, dt=1e-2, u=lambda t, b=b: u(t)[b])
        np.testing.assert_array_equal(batched["y"][:, b], alone["y"])


@pytest.mark.parametrize("block", BLOCKS)
def test_docstring_example_builds(block):
    """The one-line YAML Example names the block and its parameters resolve."""
    example = block.__doc__.split("Example")[-1].split("``")[1]
    ((_, spec),) = yaml.safe_load(example).items()
    assert spec["type"] == block.__name__
    BlockHarness(block, **spec["params"])
