"""Trainers: traingda rule, the thesis recipe (P = 2), restarts and the final choice."""

import numpy as np
import pytest
import torch

from acsflow.fdi.observers.atdnn import ATDNN
from acsflow.fdi.observers.recall import recall
from acsflow.fdi.observers.train import (
    AdamConfig,
    NetConfig,
    RunResult,
    ThesisConfig,
    ThesisTrainer,
    choose_final,
    recurrent_mse,
    train,
    traingda,
)


def _plant(T=300, seed=0):
    """A first-order nonlinear lag: y(n) = 0.8 y(n-1) + 0.2 tanh(1.5 u(n-1))."""
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.uniform(-1, 1, T // 10 + 1), 10)[:T]
    y = np.zeros(T)
    for n in range(1, T):
        y[n] = 0.8 * y[n - 1] + 0.2 * np.tanh(1.5 * u[n - 1])
    return u, y


def _tensors(u, y):
    return [(torch.as_tensor(u)[None, :, None], torch.as_tensor(y)[None])]


def test_traingda_rule():
    assert traingda(0.85, 1.0, 1.05) == pytest.approx((0.85 * 0.7, False))  # > 1.04 x: discard
    lr, ok = traingda(0.85, 1.0, 0.9)
    assert ok and lr == pytest.approx(0.85 * 1.05)  # improved
    assert traingda(0.85, 1.0, 1.03) == (0.85, True)  # slightly worse: kept, lr unchanged


def test_thesis_epoch_discards_a_step_that_raises_the_error():
    u, y = _plant()
    net = ATDNN().init_(0)
    tr = ThesisTrainer(net, _tensors(u, y), ThesisConfig(lr_w=500.0))
    before, mse0 = net.flat().clone(), tr.mse
    info = tr.epoch()
    assert info["tried"] > 1.04 * mse0 and not info["accepted"]
    assert tr.lr == pytest.approx(500.0 * 0.7)
    assert torch.equal(net.flat(), before) and tr.mse == mse0
    assert tr.curve == [mse0, mse0]


def test_thesis_epoch_keeps_a_step_that_lowers_the_error():
    u, y = _plant()
    net = ATDNN().init_(0)
    tr = ThesisTrainer(net, _tensors(u, y), ThesisConfig(lr_w=0.05))
    mse0 = tr.mse
    info = tr.epoch()
    assert info["accepted"] and tr.mse < mse0
    assert tr.lr == pytest.approx(0.05 * 1.05)
    assert len(tr.tail) == 150  # one entry per P = 2 update interval


def test_thesis_recipe_smoke():
    u, y = _plant(T=200)
    uv, yv = _plant(T=200, seed=1)
    seen = []
    r = train((u, y), val=(uv, yv), method="thesis", config=ThesisConfig(epochs=3, P=2),
              restarts=2, n_jobs=1, progress=seen.append, data_description="synthetic lag")
    assert r.choice in ("average", "best") and len(r.runs) == 2
    assert r.val_average is not None and r.val_best is not None
    assert r.val_mse == min(r.val_average, r.val_best)
    assert all(len(run.curve) == 4 for run in r.runs)  # initial + 3 epochs
    assert [e["step"] for e in seen] == [1, 2, 3, 1, 2, 3]
    meta = r.model.meta
    assert meta["seeds"] == [0, 1] and meta["data"] == "synthetic lag"
    assert meta["validation"] == "held-out" and np.isfinite(meta["train_mse"])


def test_adam_restarts_in_two_processes_select_by_recurrent_validation():
    u, y = _plant(T=300)
    r = train((u, y), method="adam", config=AdamConfig(iters=40, val_every=20), restarts=2,
              seed=10, n_jobs=2, progress=lambda e: None)
    assert [run.seed for run in r.runs] == [10, 11]
    assert r.choice == "best" and r.val_mse == min(run.val_mse for run in r.runs)
    un = r.model.in_norm.apply(u[:, None])
    yn = r.model.out_norm.apply(y[:, None])[:, 0]
    assert recurrent_mse(r.model, [(un, yn)]) == pytest.approx(r.val_mse, rel=1e-12)


# ----- averaging over runs against the best single run -----
def _truth_and_data():
    true = ATDNN().init_(4, w_range=1.0)
    rng = np.random.default_rng(3)
    u = np.repeat(rng.uniform(-1, 1, 41), 10)[:400]
    y0 = 0.0
    for _ in range(200):  # start at rest: ŷ(-1) = ŷ(0), as recurrent_mse assumes (y0 = y(0))
        y0 = recall(true.to_model(), u[:1], y0=y0, normalised=True)[0, 0]
    y = recall(true.to_model(), u, y0=y0, normalised=True)[0]
    assert abs(y[0] - y0) < 1e-13
    return true, [(u[:, None], y)]


def _run(vec, val):
    net = ATDNN()
    net.set_flat_(vec)
    return RunResult(0, vec.numpy(), 0.0, recurrent_mse(net.to_model(), val), [], 0.0)


def test_averaging_permuted_networks_falls_back_to_the_best_run():
    true, val = _truth_and_data()
    perm = torch.tensor([3, 5, 0, 1, 4, 2])
    twin = ATDNN()
    with torch.no_grad():  # the same function with its first-layer neurons permuted
        twin.weights[0].copy_(true.weights[0][perm])
        twin.delays[0].copy_(true.delays[0][perm])
        twin.weights[1].copy_(true.weights[1][:, perm])
        twin.delays[1].copy_(true.delays[1][:, perm])
        for li in (2,):
            twin.weights[li].copy_(true.weights[li])
            twin.delays[li].copy_(true.delays[li])
    runs = [_run(true.flat(), val), _run(twin.flat(), val)]
    assert runs[0].val_mse < 1e-20 and runs[1].val_mse < 1e-20
    model, choice, v, v_avg, v_best = choose_final(NetConfig(), runs, val, {})
    assert choice == "best" and v_avg > 1e-4 and v == v_best


def test_averaging_wins_when_runs_scatter_around_one_network():
    true, val = _truth_and_data()
    delta = torch.as_tensor(np.random.default_rng(0).normal(0, 0.05, true.flat().numel()))
    runs = [_run(true.flat() + delta, val), _run(true.flat() - delta, val)]
    model, choice, v, v_avg, v_best = choose_final(NetConfig(), runs, val, {})
    assert choice == "average" and v_avg < 1e-20 < v_best
    assert np.allclose(np.concatenate([w.ravel() for w in model.weights]),
                       np.concatenate([w.detach().numpy().ravel() for w in true.weights]))


def test_steady_mse_is_the_recalls_steady_state_error():
    """steady_mse at a point = (recall's steady estimate under the point's input held for
    ever − y)²: the delays play no part once everything is constant."""
    from acsflow.fdi.observers.train import steady_mse, wheel_law_points

    net = ATDNN((6, 3, 1), u_lag=0).init_(2, 0.5, (0.0, 20.0))
    pts = np.array([[0.3, -0.1], [-0.5, 0.2]])
    held = recall(net.to_model(), np.repeat(pts[:, :1], 600, 1), y0=pts[:, 1])[:, -1]
    with torch.no_grad():
        got = float(steady_mse(net, torch.as_tensor(pts)))
    assert got == pytest.approx(np.mean((held - pts[:, 1]) ** 2), rel=1e-6)
    assert wheel_law_points((1e-4, -5e-5), 0.005) == ((0.02, -1e-4), (-0.01, 5e-5))


def test_steady_weight_pins_the_recurrent_steady_gain():
    """The plant's steady law y = tanh(1.5 u) given as steady points: with the constraint
    the trained network's recurrent steady state under held inputs is the law's."""
    u, y = _plant(400)
    levels = np.array([-0.3, -0.1, 0.1, 0.3])
    steady = tuple((float(v), float(np.tanh(1.5 * v))) for v in levels)
    errs = []
    for weight in (0.0, 100.0):
        res = train((u, y), method="adam", restarts=1, n_jobs=1, normalise=False,
                    net=NetConfig(u_lag=1), config=AdamConfig(iters=600, val_every=100,
                                                              steady=steady,
                                                              steady_weight=weight))
        held = recall(res.model, np.repeat(levels[:, None], 300, 1), y0=0.0)[:, -1]
        errs.append(np.max(np.abs(held - np.tanh(1.5 * levels))))
    assert errs[1] < 0.01 and errs[1] < 0.5 * errs[0], errs


def test_symmetric_scaling_keeps_zero_at_zero():
    """'symmetric' maps ±max|x| to ±1 and 0 to 0 (the referenced command's operating
    point); min-max maps 0 elsewhere; an unknown scaling is one line."""
    from acsflow.fdi.observers.train import fit_norms

    seqs = [(np.array([[-2.0], [0.5], [8.0]]), np.array([0.01, -0.04, 0.0]))]
    i_n, o_n = fit_norms(seqs, "symmetric")
    assert i_n.apply(np.array([[0.0], [8.0], [-8.0]]))[:, 0].tolist() == [0.0, 1.0, -1.0]
    assert float(o_n.apply(np.array([[0.0]]))[0, 0]) == 0.0
    assert float(o_n.apply(np.array([[0.04]]))[0, 0]) == 1.0
    assert abs(float(fit_norms(seqs, True)[0].apply(np.array([[0.0]]))[0, 0])) > 0.5
    with pytest.raises(ValueError, match="unknown scaling 'zscore'"):
        fit_norms(seqs, "zscore")
