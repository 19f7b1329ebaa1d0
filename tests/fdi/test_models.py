"""The committed observers: loadable, the thesis layout, and reproduced by make models.

What is reproducible (README, models/README.md): retraining is bit for bit on one machine
(same CPU family, same torch thread count); across machines (Intel vs AMD: torch's BLAS
kernels round differently) the retrained weights differ in the 4th-5th digit, so the
retrained yaw model is checked against the committed one by what it is for: its recall
residual on the training data (RMS within RECALL_TOL) and its FDI outcome (declared faults
and false alarms, declaration times within DECLARE_TOL_MIN) on a short fault scenario.
"""

import os
import shlex

import numpy as np
import pytest

from acsflow import cli
from acsflow.fdi.observers.detectors import Detector
from acsflow.fdi.observers.inputs import exo
from acsflow.fdi.observers.model import load_model
from acsflow.fdi.observers.recall import recall
from acsflow.fdi.scenarios import datasets
from acsflow.fdi.studies import one_axis

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RECALL_TOL = 0.02  # relative: residual RMS of the retrained model vs the committed one
DECLARE_TOL_MIN = 1.0  # declaration times of the two models [min]


@pytest.mark.parametrize("axis", ["roll", "pitch", "yaw"])
def test_committed_model_is_the_thesis_layout(axis):
    m = load_model(os.path.join(ROOT, "models", f"{axis}.npz"))
    assert m.layers == (6, 3, 1) and m.n_params() == (33, 33) and m.biases is None
    assert m.exo_input == "referenced" and m.meta["data_set"]["axis"] == axis
    with open(os.path.join(ROOT, "models", f"{axis}.txt")) as fh:
        assert fh.read().strip() == m.describe()


def _train(argv: list[str], out: str) -> None:
    argv = list(argv)
    argv[argv.index("--out") + 1] = out
    argv += ["--n-jobs", "1"]  # restarts in-process: one thread layout
    assert cli.main(argv) == 0


def _committed_argv() -> list[str]:
    committed = load_model(os.path.join(ROOT, "models", "yaw.npz"))
    return shlex.split(committed.meta["command"])[1:]  # drop the leading "acsflow"


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    """This module's own simulated-data cache: the thesis set simulated here, never a file
    another test left in the shared cache."""
    return str(tmp_path_factory.mktemp("data"))


@pytest.fixture(scope="module")
def retrained(tmp_path_factory, data_dir):
    """yaw retrained by the command in the committed model's manifest."""
    out = str(tmp_path_factory.mktemp("models") / "yaw.npz")
    _train(_committed_argv() + ["--data-dir", data_dir], out)
    return os.path.join(ROOT, "models", "yaw.npz"), out


def test_training_is_bit_for_bit_on_one_machine(tmp_path):
    """Two trainings in one process (same CPU, same threads): every number equal."""
    argv = _committed_argv()
    argv[argv.index("--iters") + 1] = "200"
    argv[argv.index("--restarts") + 1] = "1"
    _train(argv, str(tmp_path / "a.npz"))
    _train(argv, str(tmp_path / "b.npz"))
    a, b = load_model(tmp_path / "a.npz"), load_model(tmp_path / "b.npz")
    for x, y in zip(a.weights + a.delays, b.weights + b.delays, strict=True):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(a.in_norm.lo, b.in_norm.lo)
    np.testing.assert_array_equal(a.out_norm.hi, b.out_norm.hi)


def test_retrained_yaw_recalls_like_the_committed_model(retrained, data_dir):
    rec = datasets.records("thesis", "yaw", cache_dir=data_dir)
    assert rec.torque.shape == (1, 4000)  # 400 min of 6-s samples (diagrams/training.yaml)
    rms = []
    for path in retrained:  # the trained model's own recall on its training records
        model = load_model(path)
        x = exo(model.exo_input, rec.command, rec.speed, np.full(rec.command.shape[0], 23.0))
        r = rec.torque - recall(model, x, exo0=model.u0)
        rms.append(float(np.sqrt(np.mean(r[:, 1:] ** 2))))
    print(f"recall residual RMS: committed {rms[0]:.6g}, retrained {rms[1]:.6g} N*m")
    assert abs(rms[1] - rms[0]) <= RECALL_TOL * rms[0], rms
    # and it explains most of the torque (the residual is mostly the steps' first samples)
    assert rms[1] < 0.5 * float(np.sqrt(np.mean(rec.torque[:, 1:] ** 2)))


def test_retrained_yaw_gives_the_committed_models_fdi_outcome(retrained):
    """5 deg, seed 7, 140 min, the committed thresholds, each model in the loop
    (diagrams/fdi/axis.yaml): V_bus 8 -> 0 and 3 V at 100 min (declared), 8 -> 5 V (not
    felt) and fault-free (no alarm); same flags, same times within DECLARE_TOL_MIN."""
    cases = [one_axis.case("yaw", 5.0, 25.0, one_axis.FAULT_SEED, fault)
             for fault in (("vbus", 0.0), ("vbus", 3.0), ("vbus", 5.0), None)]
    curves = os.path.join(ROOT, "models", "yaw_thresholds.npz")
    first = []
    for path in retrained:
        sw = one_axis.run(cases, "models-fdi", Detector.named("atdnn", model=path), "yaw", curves,
                       duration_s=140 * 60.0, progress=False)
        first.append(one_axis.decided(sw).first_flag_min())
    declared = [np.isfinite(f) for f in first]
    np.testing.assert_array_equal(declared[0], declared[1])
    assert list(declared[0]) == [True, True, False, False], first  # the thesis's outcome
    assert np.all(np.abs(first[0] - first[1])[declared[0]] <= DECLARE_TOL_MIN), first
