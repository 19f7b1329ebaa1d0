"""``acsflow fdi train`` on tiny inputs (simulation stubbed); a bad model file for a study."""

import numpy as np
import pytest

from acsflow import cli
from acsflow.fdi.observers.model import load_model
from acsflow.fdi.scenarios import datasets


def _fake_records(name, axis, duration=None, seeds=None, backend="compiled", sim=None):
    """A first-order lag from command to torque, one run per case (no simulation)."""
    cs = datasets.cases(name, seeds)[:2]
    T = 120
    rng = np.random.default_rng(0)
    cmd = np.repeat(rng.uniform(1.5, 2.5, (len(cs), T // 20)), 20, axis=1)
    tq = np.zeros_like(cmd)
    for n in range(1, T):
        tq[:, n] = 0.8 * tq[:, n - 1] + 0.002 * (cmd[:, n] - 2.0)
    speed = 25.0 + np.cumsum(tq, axis=1)
    return datasets.Records(cmd, tq, speed, np.zeros_like(cmd), cs, 6.0)


@pytest.fixture
def stub(monkeypatch):
    monkeypatch.setattr(datasets, "simulate", _fake_records)


def test_train_writes_model_and_plot(tmp_path, stub, capsys):
    out = tmp_path / "m" / "yaw.npz"
    code = cli.main(["fdi", "train", "--axis", "yaw", "--data", "envelope", "--input", "speed",
                     "--restarts", "2", "--iters", "15", "--n-jobs", "1", "--quiet",
                     "--data-dir", str(tmp_path / "data"), "--out", str(out)])
    assert code == 0
    model = load_model(out)
    assert model.n_extra == 1 and model.u_lag == 0 and model.n_params() == (39, 39)
    assert model.exo_input == "speed" and model.meta["data_set"]["input"] == "speed"
    assert model.meta["data_set"]["name"] == "envelope"
    assert (tmp_path / "m" / "yaw.png").stat().st_size > 1000
    assert "chosen:" in capsys.readouterr().out
    assert list((tmp_path / "data").glob("envelope_yaw_*.npz"))


def test_truncated_model_is_one_line_exit_2(tmp_path, stub, capsys):
    model = tmp_path / "yaw.npz"
    assert cli.main(["fdi", "train", "--axis", "yaw", "--data", "thesis", "--restarts", "1",
                     "--iters", "5", "--n-jobs", "1", "--quiet", "--data-dir",
                     str(tmp_path / "data"), "--out", str(model)]) == 0
    data = model.read_bytes()
    model.write_bytes(data[: len(data) // 2])
    capsys.readouterr()
    code = cli.main(["fdi", "thresholds", "--model", str(model), "--quiet",
                     "--out", str(tmp_path / "fdi")])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "not a readable ATDNN model file" in err


def test_bad_arguments_exit_2(tmp_path, capsys):
    assert cli.main(["fdi", "train", "--axis", "yaw", "--restarts", "0"]) == 2
    assert "--restarts" in capsys.readouterr().err
    assert cli.main(["fdi", "table", "vbus", "--model", str(tmp_path / "none.npz"),
                     "--out", str(tmp_path / "fdi")]) == 2
    assert "none.npz: no such model file" in capsys.readouterr().err
