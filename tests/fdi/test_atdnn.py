"""The torch ATDNN: delay gradients, windowed and recurrent forwards, learning a delay."""

import numpy as np
import pytest
import torch

from acsflow.fdi.observers.atdnn import ATDNN, split_delay
from acsflow.fdi.observers.train import AdamConfig, NetConfig, train

F64 = torch.float64


def _net(seed=3, **kw):
    net = ATDNN(**kw).init_(seed, w_range=1.0, tau_range=(0.1, 8.0))
    with torch.no_grad():  # keep delays away from integers (the interpolation's kinks)
        for d in net.delays:
            d.copy_(torch.floor(d) + 0.2 + 0.6 * (d - torch.floor(d)))
    return net


def _data(B=2, T=120, E=1, seed=0):
    g = torch.Generator().manual_seed(seed)
    return (torch.rand(B, T, E, generator=g, dtype=F64) * 2 - 1,
            torch.rand(B, T, generator=g, dtype=F64) * 2 - 1)


def test_thesis_layout_has_33_weights_and_33_delays():
    net = ATDNN()
    assert sum(w.numel() for w in net.weights) == 33
    assert sum(d.numel() for d in net.delays) == 33
    assert net.biases is None


def test_split_delay_clamps_and_caps():
    k, a = split_delay(torch.tensor([-1.0, 0.0, 3.4, 199.5, 200.0, 250.0], dtype=F64), 200.0)
    assert k.tolist() == [0, 0, 3, 199, 199, 199]
    assert torch.allclose(a, torch.tensor([0.0, 0.0, 0.4, 0.5, 1.0, 1.0], dtype=F64))


@pytest.mark.parametrize("mode", ["series", "parallel"])
def test_delay_gradient_matches_central_difference(mode):
    net, (exo, y) = _net(), _data()

    def loss():
        out = net(exo, y) if mode == "series" else net.parallel(exo, y0=y[:, 0])
        return ((out - y) ** 2).sum()

    net.zero_grad()
    loss().backward()
    h = 1e-6
    for li, d in enumerate(net.delays):
        for idx in [(0, 0), (d.shape[0] - 1, d.shape[1] - 1)]:
            with torch.no_grad():
                d[idx] += h
                up = loss().item()
                d[idx] -= 2 * h
                down = loss().item()
                d[idx] += h
            fd = (up - down) / (2 * h)
            assert d.grad[idx].item() == pytest.approx(fd, rel=1e-6, abs=1e-9), (li, idx)


def test_windowed_series_forward_equals_full():
    net, (exo, y) = _net(), _data()
    xin, x0 = net.inputs(exo, y)
    full = net.series(xin, x0)
    for lo, hi in [(0, 2), (5, 7), (60, 62), (118, 120)]:
        assert torch.allclose(net.series(xin, x0, (lo, hi)), full[:, lo:hi], atol=1e-15)


@pytest.mark.parametrize("kw", [{}, {"u_lag": 0}, {"exo_input": "speed", "bias": True}])
def test_parallel_equals_series_fed_its_own_estimate(kw):
    net = _net(**kw)
    exo, _ = _data(E=1 + net.spec.n_extra)
    y0 = torch.tensor([0.2, -0.4], dtype=F64)
    with torch.no_grad():
        yp = net.parallel(exo, y0=y0)
        ys = net(exo, yp, y0=y0)
    assert torch.allclose(ys, yp, atol=1e-14)


def test_truncated_bptt_gives_finite_gradients():
    net, (exo, y) = _net(), _data()
    ((net.parallel(exo, y0=y[:, 0], detach_every=10) - y) ** 2).mean().backward()
    assert all(torch.isfinite(p.grad).all() for p in net.parameters())


def test_single_neuron_learns_delay_3_4():
    rng = np.random.default_rng(0)
    T = 2000
    u = np.convolve(rng.standard_normal(T + 40), np.ones(6) / np.sqrt(6), "same")[20:20 + T]
    u = u / np.abs(u).max()  # a rich, smooth input in [-1, 1]

    def at(i):
        return u[np.clip(i, 0, None)]

    n = np.arange(T)
    y = np.tanh(0.8 * (0.6 * at(n - 3) + 0.4 * at(n - 4)))  # tanh(0.8 u(n - 3.4))
    r = train((u, y), method="adam", net=NetConfig(layers=(1,), use_y=False, u_lag=0),
              config=AdamConfig(iters=400, lr_w=0.05, lr_tau=0.1, val_every=50),
              restarts=1, n_jobs=1, normalise=False)
    assert r.model.delays[0][0, 0] == pytest.approx(3.4, abs=0.2)
    assert r.model.weights[0][0, 0] == pytest.approx(0.8, abs=0.05)
