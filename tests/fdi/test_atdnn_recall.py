"""Numpy/numba recurrent recall against the torch parallel forward."""

import numpy as np
import pytest
import torch

from acsflow.fdi.observers.atdnn import ATDNN
from acsflow.fdi.observers.normalise import MinMax
from acsflow.fdi.observers.recall import recall

CASES = [{}, {"u_lag": 0}, {"exo_input": "speed", "bias": True}, {"layers": (4, 1)},
         {"layers": (1,), "use_y": False, "u_lag": 0}, {"layers": (6, 3, 1), "tau_max": 20.0}]


@pytest.mark.parametrize("kw", CASES)
def test_recall_equals_torch_parallel(kw):
    net = ATDNN(**kw).init_(5, w_range=1.0, tau_range=(0.0, 25.0))  # some delays hit tau_max
    E = 1 + net.spec.n_extra
    g = torch.Generator().manual_seed(1)
    exo = torch.rand(3, 400, E, generator=g, dtype=torch.float64) * 2 - 1
    y0 = torch.tensor([0.3, -0.1, 0.0], dtype=torch.float64)
    with torch.no_grad():
        want = net.parallel(exo, y0=y0).numpy()
    got = recall(net.to_model(), exo.numpy(), y0=y0.numpy(), normalised=True)
    assert np.max(np.abs(got - want)) < 1e-9


def test_recall_in_physical_units_scales_in_and_out():
    net = ATDNN(u_lag=0).init_(2)
    model = net.to_model(in_norm=MinMax(np.array([-5.0]), np.array([5.0])),
                         out_norm=MinMax(np.array([-0.02]), np.array([0.04])), y0=0.01)
    u = np.random.default_rng(0).uniform(-5, 5, (2, 200))
    yn = recall(model, u / 5.0, y0=model.out_norm.apply([[0.01]])[0, 0], normalised=True)
    assert np.allclose(recall(model, u), model.out_norm.invert(yn[..., None])[..., 0], atol=1e-15)


def test_recall_of_a_long_sequence_is_causal_and_finite():
    """Recall is causal: the first 500 samples of a 20,000-sample recall are the recall of
    those 500 samples alone (speed is measured in benchmarks/atdnn_recall.py)."""
    model = ATDNN().init_(0).to_model()
    u = np.random.default_rng(0).uniform(-1, 1, (1, 20_000))
    long = recall(model, u)
    assert long.shape == u.shape and np.all(np.isfinite(long))
    np.testing.assert_array_equal(long[:, :500], recall(model, u[:, :500]))
