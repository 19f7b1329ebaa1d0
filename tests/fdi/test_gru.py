"""Training the GRU rival (torch) and its file."""

import numpy as np
import pytest

from acsflow.fdi.scenarios.datasets import Records

gru_train = pytest.importorskip("acsflow.fdi.observers.gru")
from acsflow.fdi.observers import gru_model  # noqa: E402

T = 6.0


def lag_records(seed, B=4, n=200, a=0.7):
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.uniform(-1.0, 1.0, (B, n // 10)), 10, axis=1)
    y = np.zeros_like(u)
    for k in range(n):
        y[:, k] = a * (y[:, k - 1] if k else u[:, 0]) + (1 - a) * u[:, k]
    z = np.zeros_like(u)  # zero speed: sgn(0) = 0, so the referenced command is u itself
    return Records(u, 0.002 * y, z, z, [{}] * B, T)


@pytest.fixture(scope="module")
def gru():
    # One torch thread, as fdi/observers/train.py trains the ATDNN: on these tiny tensors a
    # second thread only spins (measured: 3x the CPU time, and the other pytest-xdist worker
    # loses its core meanwhile).
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return gru_train.train_gru(lag_records(0), seed=1, iters=300, lr=3e-2, window=40,
                                   warmup=10)
    finally:
        torch.set_num_threads(threads)


def test_gru_learns_a_first_order_lag(gru):
    test = lag_records(5)  # unseen sequences
    err = gru_train.estimate(gru, test.command) - test.torque
    assert np.sqrt(np.mean(err**2)) < 0.05 * np.std(test.torque)
    assert gru.meta["train_mse"] < 5e-4 and gru.hidden == 8


def test_gru_save_load_round_trip_is_exact(gru, tmp_path):
    path = gru_model.save_gru(gru, tmp_path / "gru.npz")
    back = gru_model.load_gru(path)
    assert (back.name, back.warmup, back.meta) == (gru.name, gru.warmup, gru.meta)
    for k in gru_model.GRU_ARRAYS:
        assert np.array_equal(back.arrays[k], gru.arrays[k])


def test_gru_truncated_file_is_refused(gru, tmp_path):
    path = gru_model.save_gru(gru, tmp_path / "gru.npz")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="not a readable GRU observer file") as err:
        gru_model.load_gru(path)
    assert "\n" not in str(err.value) and str(path) in str(err.value)
