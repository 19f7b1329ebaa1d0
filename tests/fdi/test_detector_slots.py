"""Every detector file fits every slot: the same ports, and ``acsflow check`` passes with each
file of diagrams/fdi/detectors/ in each diagram that has a detector slot (one-axis, three-axis,
scenario, campaign, demo), and ``acsflow fdi declared`` reads one-axis and three-axis results
alike."""

from __future__ import annotations

import glob
import os

import numpy as np
import pytest
import yaml

from acsflow import cli
from acsflow.fdi.observers.detectors import (
    DETECTOR_DIR,
    MODELS_DIR,
    Detector,
    three_axis_keys,
)
from acsflow.fdi.plant import AXES
from acsflow.runtime.manifest import REPO

FILES = sorted(glob.glob(os.path.join(DETECTOR_DIR, "*.yaml")))
NAMES = {"confirmed": "physics_cusum&linear"}
"""The detector a file stands for (its stem; confirmed.yaml: a pair)."""
FDI = os.path.join(REPO, "diagrams", "fdi")
SLOTS = {"one-axis": (os.path.join(FDI, "axis.yaml"), None),
         "three-axis": (os.path.join(REPO, "diagrams", "patterns", "F1.yaml"), "fdi"),
         "scenario": (os.path.join(FDI, "three_axis.yaml"), "fdi"),
         "demo": (os.path.join(FDI, "demo.yaml"), "best")}   # its slot: top-level parameters
# (the envelope campaign has no slot in a diagram now: its chains replay the plant's
# telemetry through each detector file, tests/fdi/test_replay.py and test_envelope_campaign.py)
"""Slot diagram -> (file, the subsystem holding diagrams/fdi/acs.yaml's three slots)."""


def _detector(path: str, slot: str) -> Detector:
    stem = os.path.splitext(os.path.basename(path))[0]
    name = NAMES.get(stem, stem)
    # the GRUs are not committed per axis (acsflow fdi train-gru): the yaw one stands in
    return Detector.named(name, model=os.path.join(MODELS_DIR, "yaw_gru.npz")
                          if name == "gru" else None)


def _curves(det: Detector, axis: str):
    """Any existing curves of the right kind (the check reads their window and shape)."""
    def one(d):
        at = "yaw" if d.spec.name == "gru" else axis
        path = d.committed_curves(axis) or os.path.join(MODELS_DIR, d.spec.curves.format(axis=at))
        # curves designed on the one-axis runs at first use (not committed): the thesis's
        return path if os.path.isfile(path) else os.path.join(MODELS_DIR, f"{at}_thresholds.npz")
    return tuple(one(det.part(i)) for i in range(2)) if det.confirmed else one(det)


def _overrides(det: Detector, at: str | None) -> list[str]:
    if at is None:
        over = det.overrides("yaw", _curves(det, "yaw"))
    else:
        over = {}
        for axis in AXES:
            keys = {k: v.replace("fdi.", "" if at == "best" else f"{at}.")
                    for k, v in three_axis_keys(axis).items()}
            over.update(det.overrides(axis, _curves(det, axis), keys,
                                      slot=f"{at}/detect_{axis}"))
    return [f"--set={k}={v}" for k, v in over.items()]


def test_every_detector_file_has_the_same_ports():
    ports = {}
    for path in FILES:
        with open(path) as fh:
            d = yaml.safe_load(fh)
        ports[os.path.basename(path)] = (tuple(d["inports"]), tuple(d["outports"]))
    assert len(ports) >= 8
    assert len(set(ports.values())) == 1, ports
    inports, outports = next(iter(ports.values()))
    assert inports == ("command", "clipped", "torque", "speed", "mean_speed", "setpoint")
    assert outports == ("residual", "filtered", "upper", "lower", "outside", "since_min",
                        "flag", "onset_min", "severity")


@pytest.mark.parametrize("slot", list(SLOTS))
def test_every_detector_file_checks_in_the_slot(slot, tmp_path, capsys, monkeypatch):
    """``acsflow check`` with each detector file in the slot: exit 0, and the flattened
    diagram holds that file's observer (the check printed its blocks)."""
    monkeypatch.chdir(REPO)
    diagram, at = SLOTS[slot]
    checked = 0
    for path in FILES:
        det = _detector(path, slot)
        argv = ["check", diagram, *_overrides(det, at)]
        code = cli.main(argv)
        out, err = capsys.readouterr()
        if det.name == "gru" and slot not in ("one-axis",):
            # only a yaw GRU stands in (not committed per axis): a slot on another axis
            # refuses it in one line per file (the files know their axis)
            assert code == 2 and "is a model for the yaw axis, but the slot" in err, err
            checked += 1
            continue
        assert code == 0, f"{slot}, {os.path.basename(path)}: {err.strip()}"
        block = {"physics": "PhysicsWheelObserver", "atdnn": "ATDNNObserver",
                 "linear": "LinearWheelObserver", "gru": "GRUObserver",
                 "baseline": "TrimReference"}[det.spec.name.split("_")[0]]
        assert block in out and out.strip().endswith(f"ok: {argv[1]}")
        checked += 1
    assert checked == len(FILES)


def test_declared_reads_one_axis_and_three_axis_results(tmp_path, capsys, monkeypatch):
    """``acsflow fdi declared`` on a one-axis result (detect.*: one wheel) and on a
    three-axis one (fdi.*: three): the same rising-edge declarations, one line each."""
    from acsflow.runtime.results import Results

    t = np.arange(0.0, 3600.0 + 1, 6.0)
    flag = ((t >= 1800.0) & (t < 2400.0)).astype(float)
    one = {f"detect.{k}": np.zeros((t.size, 1)) for k in
           ("filtered", "upper", "lower", "outside", "onset_min", "severity")}
    one["detect.flag"] = flag[:, None]
    one["detect.onset_min"][:] = 10.0
    one["detect.severity"][:] = 3.0
    three = {k.replace("detect.", "fdi."): np.repeat(v[:, :, None], 3, axis=2)
             for k, v in one.items()}
    three["fdi.flag"][:, :, :2] = 0.0   # only yaw flags
    lines = {}
    for name, signals in (("axis", one), ("acs", three)):
        path = str(tmp_path / f"{name}.npz")
        Results(t, signals, {k: "" for k in signals}, {}).save(path)
        assert cli.main(["fdi", "declared", path]) == 0
        lines[name] = [ln for ln in capsys.readouterr().out.splitlines() if "declared at" in ln]
    assert lines["axis"] == ["yaw: declared at 30.0 min (excursion from 10.0 min, large)"]
    assert lines["acs"] == ["yaw: declared at 30.0 min (excursion from 10.0 min, large)"]


def test_the_physics_detectors_by_name_default_to_their_committed_curves():
    """``--detector physics|physics_cusum|atdnn_envelope``: the committed envelope-designed
    curves, read as they are (nothing simulated); the others are designed (not here)."""
    from acsflow.fdi.decision.thresholds import Thresholds
    from acsflow.fdi.studies import one_axis
    from acsflow.fdi_commands.threeaxis import detector_name

    want = {"physics": "physics_thresholds.npz",
            "physics_cusum": "physics_cusum_thresholds.npz",
            "atdnn_envelope": "pitch_envelope_thresholds.npz"}
    for name, file in want.items():
        assert detector_name(name) == name
        th, path = one_axis.detector_curves(Detector.named(name), "pitch")
        assert path == os.path.join(MODELS_DIR, file)
        assert th.window == Thresholds.load(path).window
        assert Detector.named(name).model_of("pitch").startswith(MODELS_DIR)
    th, path = one_axis.detector_curves(Detector.named("physics_cusum&physics"), "yaw")
    assert path == (os.path.join(MODELS_DIR, "physics_cusum_thresholds.npz"),
                    os.path.join(MODELS_DIR, "physics_thresholds.npz"))
    assert Detector.named("atdnn").committed_curves("yaw") is None
