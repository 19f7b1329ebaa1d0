"""The GRUObserver block (numpy, in the diagrams) against torch's own GRU recall."""

import os
import subprocess
import sys

import numpy as np
import pytest

from acsflow.fdi.observers.gru_model import GRU_ARRAYS, GRUModel, GRUObserver, gru_params, save_gru
from acsflow.fdi.observers.normalise import MinMax
from acsflow.runtime.harness import BlockHarness


def _model(hidden=3, seed=0) -> GRUModel:
    rng = np.random.default_rng(seed)
    shapes = {"weight_ih_l0": (3 * hidden, 1), "weight_hh_l0": (3 * hidden, hidden),
              "bias_ih_l0": (3 * hidden,), "bias_hh_l0": (3 * hidden,), "head_w": (hidden,),
              "head_b": ()}
    arrays = {k: rng.normal(0.0, 0.8, shapes[k]) for k in GRU_ARRAYS}
    return GRUModel("t", arrays, MinMax(np.array([-0.5]), np.array([0.7])),
                    MinMax(np.array([-2e-3]), np.array([3e-3])), warmup=5)


def test_block_recall_equals_torch(tmp_path):
    torch_gru = pytest.importorskip("acsflow.fdi.observers.gru")
    model = _model()
    path = save_gru(model, tmp_path / "m.npz")
    u = np.sin(np.arange(40) * 0.37) * 0.5 + 0.1
    want = torch_gru.estimate(model, u[None])[0]
    h = BlockHarness(GRUObserver, **gru_params(str(path)), period_s=6.0)
    got = h.simulate(6.0 * (u.size - 1), 6.0, command=lambda t: u[int(round(t / 6.0))],
                     torque=0.0)
    np.testing.assert_allclose(got["estimate"], want, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(got["residual"], -want, rtol=1e-12, atol=1e-15)
    assert np.ptp(want) > 1e-4  # the sequence moves the estimate: the check is not vacuous


def test_no_torch_at_import():
    code = ("import sys, acsflow.fdi.observers.gru_model, acsflow.fdi.registry; "
            "sys.exit('torch' in sys.modules)")
    env = dict(os.environ)
    assert subprocess.run([sys.executable, "-c", code], env=env).returncode == 0


def test_bad_file_is_one_line(tmp_path):
    bad = tmp_path / "x.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match=r"x\.npz: not a readable GRU observer file"):
        gru_params(str(bad))
