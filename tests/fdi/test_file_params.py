"""File-valued parameters (FileParam): trained weights and threshold curves loaded into
blocks by the diagram loader, relative to the diagram file, with one-line errors."""

import os
import shutil

import numpy as np
import pytest

from acsflow.blocks.detection import MovingAverage, PersistenceDecision, ThresholdComparator
from acsflow.fdi.decision.thresholds import Thresholds
from acsflow.fdi.observers.observer import observer_params
from acsflow.fdi.registry import REGISTRY
from acsflow.runtime.errors import DiagramError
from acsflow.runtime.loader import load_diagram

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODELS = os.path.join(ROOT, "models")

DIAGRAM = """schema: 1
diagram: t
parameters:
  model: {model}
blocks:
  src: {{type: Constant, params: {{value: 2.0}}}}
  obs: {{type: ATDNNObserver, params: {{model: $model{extra}}}}}
connections:
  - src.y -> obs.command
  - src.y -> obs.torque
simulation: {{dt: 6.0, duration: 60.0, integrator: euler}}
"""


def _write(folder, model="data/yaw.npz", extra=""):
    path = folder / "d.yaml"
    path.write_text(DIAGRAM.format(model=model, extra=extra))
    return str(path)


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "data").mkdir()
    shutil.copy(os.path.join(MODELS, "yaw.npz"), tmp_path / "data" / "yaw.npz")
    return tmp_path


def test_model_file_relative_to_the_diagram(folder, monkeypatch):
    monkeypatch.chdir(ROOT)  # not the diagram's folder: the path must not resolve from here
    flat = load_diagram(_write(folder), REGISTRY)
    got = flat.nodes["obs"].params[0]
    want = observer_params(os.path.join(MODELS, "yaw.npz"))
    for key, value in want.items():
        np.testing.assert_array_equal(np.asarray(got[key], float), np.asarray(value, float))
    assert os.path.join(str(folder), "data", "yaw.npz") in flat.files  # in the manifest


@pytest.mark.parametrize("model,extra,message", [
    ("data/none.npz", "", "file not found"),
    ("data/yaw.txt", "", "is not a .npz file"),
    ("data/yaw.npz", ", weights: [1.0, 2.0]", "set both here and by file parameter 'model'"),
    ("data/bad.npz", "", "bad.npz"),
])
def test_bad_file_parameters_are_one_line_errors(folder, model, extra, message):
    (folder / "data" / "bad.npz").write_bytes(b"not a zip file")
    (folder / "data" / "yaw.txt").write_text("x")
    with pytest.raises(DiagramError) as info:
        load_diagram(_write(folder, model, extra), REGISTRY)
    text = str(info.value)
    assert message in text and "d.yaml:" in text
    assert len(text.strip().splitlines()) == 1


def test_threshold_file_fills_the_decision_blocks():
    path = os.path.join(MODELS, "yaw_thresholds.npz")
    th = Thresholds.load(path)
    comp = ThresholdComparator.files[0].read(path)
    np.testing.assert_array_equal(comp["upper"], th.upper)
    np.testing.assert_array_equal(comp["lower"], th.lower)
    assert MovingAverage.files[0].read(path) == {"window": th.window}
    assert PersistenceDecision.files[0].read(path) == {"persist_min": th.persist_min}


def test_a_parameter_the_pattern_sets_cannot_be_overridden_in_its_subsystem():
    """F1 passes its setpoint to acs.yaml: --set acs.yaw_setpoint_deg would silently beat
    F1's own setpoint_deg, so it is a one-line error naming the parent's line."""
    f1 = os.path.join(ROOT, "diagrams", "patterns", "F1.yaml")
    with pytest.raises(DiagramError) as info:
        load_diagram(f1, REGISTRY, [{"acs.yaw_setpoint_deg": 4.0}])
    text = str(info.value)
    assert "F1.yaml:" in text and "override the parent's parameter" in text
    assert len(text.strip().splitlines()) == 1
    flat = load_diagram(f1, REGISTRY, [{"acs.inertia": [17.0, 15.0, 20.0]}])  # F1 leaves it
    assert flat.nodes["acs/body"].params[0]["inertia"] == [17.0, 15.0, 20.0]
