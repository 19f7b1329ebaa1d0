"""Detectors by name: the slot's diagram file, trained files and overrides."""

import argparse
import os

import pytest

from acsflow.fdi.observers.detectors import (
    DETECTOR_DIR,
    MODELS_DIR,
    NO_FILE,
    SPECS,
    Detector,
    gru_dir,
    of_file,
    three_axis_keys,
)
from acsflow.fdi_commands.threeaxis import detector_name
from acsflow.runtime.yamlfile import load_yaml


def test_a_single_detector_fills_the_slot():
    over = Detector.named("atdnn").overrides("roll", "c.npz")
    assert over == {"detector": os.path.join(DETECTOR_DIR, "atdnn.yaml"),
                    "model": os.path.join(MODELS_DIR, "roll.npz"),
                    "curves": os.path.abspath("c.npz")}
    assert Detector.named("linear").overrides("yaw", "c.npz")["model"] == NO_FILE
    for name in ("atdnn", "linear", "baseline", "gru", "atdnn&linear"):
        assert os.path.isfile(Detector.named(name).file)


def test_every_spec_line_names_files_that_exist():
    """The one table: each generator's diagram (the command it wires, the decision it
    has), its committed curves and trained files."""
    for s in SPECS:
        doc = load_yaml(s.file)
        wired = [port for port in ("command", "clipped") if doc["inports"][port]["to"]]
        assert wired == [{"raw": "command", "clipped": "clipped"}[s.command]], s.name
        decision = doc["blocks"]["decision"]["type"]
        assert decision == {"rule": "../decision.yaml",
                            "cusum": "../decision_cusum.yaml"}[s.rules[0]], s.name
        for axis in ("roll", "pitch", "yaw"):
            if s.committed:
                assert os.path.isfile(Detector(s).committed_curves(axis))
            if s.trained and not s.gru_folder:
                assert Detector(s).model_of(axis).startswith(MODELS_DIR)
    assert [of_file(f"m/roll{end}") for end in ("_gru.npz", "_envelope.npz", ".npz")] == \
        ["gru", "atdnn_envelope", "atdnn"]
    assert Detector.named("physics_cusum&linear").part(1) == Detector(SPECS[4])


def test_the_gru_rivals_folder_is_an_argument_with_a_per_user_default(monkeypatch, tmp_path):
    """Not the checkout: $ACSFLOW_GRU_DIR, else the user's cache; a detector's own
    ``gru_models`` first; a missing file is named; `fdi campaign --gru-models` sets it."""
    from acsflow.cli import build_parser

    monkeypatch.setenv("ACSFLOW_GRU_DIR", str(tmp_path / "given"))
    assert gru_dir() == str(tmp_path / "given")
    monkeypatch.delenv("ACSFLOW_GRU_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert gru_dir() == str(tmp_path / "xdg" / "acsflow" / "models")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "pitch_gru.npz").write_bytes(b"")
    det = Detector.named("atdnn&gru", gru_models=str(tmp_path / "mine"))
    assert det.part(1).model_of("pitch") == str(tmp_path / "mine" / "pitch_gru.npz")
    assert det.part(0).model_of("pitch") == os.path.join(MODELS_DIR, "pitch.npz")
    with pytest.raises(ValueError, match=r"xdg/acsflow/models/pitch_gru.npz: no such model"):
        Detector.named("gru").model_of("pitch")
    args = build_parser().parse_args(["fdi", "campaign", "--gru-models", "g"])
    assert args.gru_models == "g"


def test_a_confirmed_pair_gives_b_its_own_curves_in_the_slot():
    over = Detector.named("atdnn&linear").overrides("pitch", ("a.npz", "b.npz"),
                                                    three_axis_keys("pitch"), "fdi/detect_pitch")
    assert over["fdi.detector"] == os.path.join(DETECTOR_DIR, "confirmed.yaml")
    assert over["fdi.pitch_model"] == os.path.join(MODELS_DIR, "pitch.npz")
    assert over["fdi.pitch_curves"] == os.path.abspath("a.npz")
    assert over["fdi/detect_pitch.b_detector"] == os.path.join(DETECTOR_DIR, "linear.yaml")
    assert over["fdi/detect_pitch.b_curves"] == os.path.abspath("b.npz")


def test_missing_model_and_unknown_names_are_one_line():
    with pytest.raises(ValueError, match=r"nowhere/yaw\.npz: no such model file \(atdnn\)"):
        Detector.named("atdnn", "nowhere").model_of("yaw")
    assert detector_name("atdnn&linear") == "atdnn&linear"
    with pytest.raises(argparse.ArgumentTypeError, match="unknown detector 'atdnn&kalman'"):
        detector_name("atdnn&kalman")


def test_the_slot_type_is_a_parameter_resolved_from_the_file_that_wrote_it(monkeypatch):
    from acsflow.fdi.registry import REGISTRY
    from acsflow.fdi.studies import one_axis
    from acsflow.runtime.errors import DiagramError
    from acsflow.runtime.loader import load_diagram
    from acsflow.runtime.manifest import REPO

    blocks = lambda flat: {p: n.block.__name__ for p, n in flat.nodes.items()  # noqa: E731
                           if p.startswith("detect/observer")}
    own = load_diagram(one_axis.DIAGRAM, REGISTRY, duration=60.0)  # detectors/atdnn.yaml
    assert blocks(own) == {"detect/observer": "ATDNNObserver"}
    monkeypatch.chdir(REPO)  # a --set path is relative to the working folder
    linear = load_diagram(one_axis.DIAGRAM, REGISTRY, [Detector.named("linear").overrides(
        "yaw", os.path.join("models", "yaw_linear_thresholds.npz"))], duration=60.0)
    assert blocks(linear) == {"detect/observer": "LinearWheelObserver"}
    with pytest.raises(DiagramError, match="subsystem file not found: .*nowhere.yaml"):
        load_diagram(one_axis.DIAGRAM, REGISTRY, [{"detector": "nowhere.yaml"}], duration=60.0)



def test_every_detector_file_has_the_ports_the_slot_wires():
    """The slot swaps detector files by their ``type:`` line: every file in
    diagrams/fdi/detectors has each inport and outport that diagrams/fdi/acs.yaml and
    axis.yaml wire to their detectors (a missing one, e.g. ``severity``, fails to load)."""
    import glob
    import re

    import yaml

    from acsflow.runtime.manifest import REPO

    fdi = os.path.join(REPO, "diagrams", "fdi")
    wired_in, wired_out = set(), set()
    for slot in ("acs.yaml", "axis.yaml"):
        with open(os.path.join(fdi, slot)) as fh:
            for line in yaml.safe_load(fh)["connections"]:
                src, dst = (x.strip() for x in line.split("->"))
                wired_out |= set(re.findall(r"^detect(?:_\w+)?\.(\w+)$", src))
                wired_in |= set(re.findall(r"^detect(?:_\w+)?\.(\w+)$", dst))
    assert {"filtered", "flag", "severity"} <= wired_out and "torque" in wired_in
    files = sorted(glob.glob(os.path.join(fdi, "detectors", "*.yaml")))
    assert len(files) >= 6
    for path in files:
        with open(path) as fh:
            spec = yaml.safe_load(fh)
        name = os.path.basename(path)
        assert wired_in <= set(spec["inports"]), (name, wired_in - set(spec["inports"]))
        assert wired_out <= set(spec["outports"]), (name, wired_out - set(spec["outports"]))
