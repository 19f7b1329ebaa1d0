"""ATDNNObserver: the block's recall equals the standalone recall; feedthrough; params."""

import numpy as np
import pytest

from acsflow.fdi.observers.atdnn import ATDNN
from acsflow.fdi.observers.model import save_model
from acsflow.fdi.observers.normalise import MinMax
from acsflow.fdi.observers.observer import ATDNNObserver, observer_params
from acsflow.fdi.observers.recall import recall
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError

T, PERIOD = 300, 6.0


def _model_file(tmp_path, **kw):
    net = ATDNN(**kw).init_(3, w_range=1.0, tau_range=(0.0, 12.0))
    E = 1 + net.spec.n_extra
    model = net.to_model(in_norm=MinMax(np.full(E, -5.0), np.full(E, 5.0)),
                         out_norm=MinMax(np.array([-0.02]), np.array([0.03])),
                         u0=np.ones(E), y0=0.001)
    return model, save_model(model, tmp_path / "obs.npz")


@pytest.mark.parametrize("u_lag", [1, 0])
def test_block_equals_standalone_recall(tmp_path, u_lag):
    model, path = _model_file(tmp_path, u_lag=u_lag)
    rng = np.random.default_rng(1)
    u, tq = rng.uniform(-5, 5, T), rng.normal(0, 0.01, T)
    h = BlockHarness(ATDNNObserver, period_s=PERIOD, sign=-1.0, **observer_params(path))
    res = h.simulate((T - 1) * PERIOD, dt=PERIOD, command=lambda t: u[round(t / PERIOD)],
                     torque=lambda t: tq[round(t / PERIOD)])
    want = recall(model, u, y0=0.001, exo0=[1.0])[0]
    assert np.max(np.abs(res["estimate"] - want)) < 1e-9
    assert np.max(np.abs(res["residual"] - (want - tq))) < 1e-9


def test_block_batched_over_scenarios(tmp_path):
    model, path = _model_file(tmp_path)
    pars = observer_params(path)
    h = BlockHarness(ATDNNObserver, scenarios=[dict(pars, y0=0.0), dict(pars, y0=0.01)])
    u = np.random.default_rng(2).uniform(-5, 5, (T, 2))
    x = h.initial_state()
    est = []
    for n in range(T):
        est.append(h.outputs(x=x, command=u[n], torque=np.zeros(2))["estimate"])
        x = h.update(x=x, command=u[n], torque=np.zeros(2))
    want = recall(model, u.T, y0=np.array([0.0, 0.01]), exo0=[1.0])
    assert np.max(np.abs(np.array(est).T - want)) < 1e-9


def test_feedthrough_declared_matches_actual(tmp_path):
    for u_lag in (1, 0):
        _, path = _model_file(tmp_path, u_lag=u_lag)
        pars = observer_params(path)
        pars["delays"] = [0.3] * len(pars["delays"])  # every path within one sample
        h = BlockHarness(ATDNNObserver, **pars)
        actual = h.feedthrough(command=1.0, torque=0.002)
        declared = h.declared_feedthrough()
        assert actual == declared
        assert ("command" in declared["estimate"]) == (u_lag == 0)


def test_inconsistent_parameters_refused():
    with pytest.raises(ParamError, match="weights has 3 elements"):
        BlockHarness(ATDNNObserver, weights=[1.0, 2.0, 3.0])


def test_model_with_extra_inputs_refused_by_observer_params(tmp_path):
    _, path = _model_file(tmp_path, exo_input="speed")
    with pytest.raises(ValueError, match="extra inputs"):
        observer_params(path)


def _scalar_args(pars, command, torque):
    """(harness, u, p) of one scenario as the compiled backend passes them (floats, arrays)."""
    h = BlockHarness(ATDNNObserver, **pars)
    plain = [float(a) if np.ndim(a) == 0 else np.ascontiguousarray(a, dtype=np.float64)
             for a in (h.arrays[q.name][0] for q in ATDNNObserver.params)]
    return h, ATDNNObserver.InputTuple(command=command, torque=torque), \
        ATDNNObserver.ParamTuple(*plain)


@pytest.mark.parametrize("u_lag", [1, 0])
def test_kernels_compile_with_numba(tmp_path, u_lag):
    import numba

    from acsflow.runtime import jitops

    jitops.register_ops()  # as the compiled backends do: _step is a kernel_function
    _, path = _model_file(tmp_path, u_lag=u_lag)
    h, u, p = _scalar_args(dict(observer_params(path), sign=-1.0), 2.5, 0.004)
    assert ATDNNObserver.compiled and not ATDNNObserver.vectorized
    x = h.initial_state()
    for _ in range(3):  # a few steps, so the ring buffers hold different samples
        want = ATDNNObserver.output(6.0, x, u, p)
        got = numba.njit(ATDNNObserver.output)(6.0, x, u, p)
        assert all(isinstance(v, float) for v in got)
        np.testing.assert_array_equal(np.asarray(want), np.asarray(got))
        w = np.zeros(0)
        nxt = numba.njit(ATDNNObserver.update)(6.0, x, u, p, w)
        np.testing.assert_array_equal(nxt, ATDNNObserver.update(6.0, x, u, p, w))
        x = nxt


def test_batch_equals_three_scenarios(tmp_path):
    _, path = _model_file(tmp_path)
    pars = observer_params(path)
    scen = [dict(pars, y0=0.0), dict(pars, y0=0.01, sign=-1.0),
            dict(pars, u0=-2.0, out_hi=0.05, weights=[0.5 * v for v in pars["weights"]])]
    hb = BlockHarness(ATDNNObserver, scenarios=scen)
    singles = [BlockHarness(ATDNNObserver, **s) for s in scen]
    rng = np.random.default_rng(4)
    x, xs = hb.initial_state(), [s.initial_state() for s in singles]
    for _ in range(40):
        cmd, tq = rng.uniform(-5, 5, 3), rng.normal(0, 0.01, 3)
        got = hb.outputs(x=x, command=cmd, torque=tq)
        nxt = hb.update(x=x, command=cmd, torque=tq)
        for b, s in enumerate(singles):
            alone = s.outputs(x=xs[b], command=cmd[b], torque=tq[b])
            for k, v in alone.items():
                np.testing.assert_array_equal(got[k][b], v)
            xs[b] = s.update(x=xs[b], command=cmd[b], torque=tq[b])
            np.testing.assert_array_equal(nxt[b], xs[b])
        x = nxt
