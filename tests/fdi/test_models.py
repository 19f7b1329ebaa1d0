"""The committed observers: loadable, the thesis layout, and reproduced exactly by make models."""

import os
import shlex

import numpy as np
import pytest

from acsflow import cli
from acsflow.fdi.model import load_model

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.mark.parametrize("axis", ["roll", "pitch", "yaw"])
def test_committed_model_is_the_thesis_layout(axis):
    m = load_model(os.path.join(ROOT, "models", f"{axis}.npz"))
    assert m.layers == (6, 3, 1) and m.n_params() == (33, 33) and m.biases is None
    assert m.exo_input == "referenced" and m.meta["data_set"]["axis"] == axis
    with open(os.path.join(ROOT, "models", f"{axis}.txt")) as fh:
        assert fh.read().strip() == m.describe()


def test_make_models_reproduces_yaw_exactly(tmp_path):
    committed = load_model(os.path.join(ROOT, "models", "yaw.npz"))
    argv = shlex.split(committed.meta["command"])[1:]  # drop the leading "acsflow"
    out = str(tmp_path / "yaw.npz")
    argv[argv.index("--out") + 1] = out
    argv += ["--n-jobs", "1"]  # restarts in-process: same single-threaded arithmetic
    assert cli.main(argv) == 0
    again = load_model(out)
    for a, b in zip(committed.weights + committed.delays, again.weights + again.delays,
                    strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(committed.in_norm.lo, again.in_norm.lo)
    np.testing.assert_array_equal(committed.out_norm.hi, again.out_norm.hi)
