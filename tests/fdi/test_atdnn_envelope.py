"""The ATDNN trained over the operating envelope (detector ``atdnn_envelope``): its data set
spans the envelope without the studies' seeds, the committed network's steady-state gain
is the healthy wheel's k_t·G_d on loads it never saw, and the name fills the slot."""

import os

import numpy as np
import pytest

from acsflow.fdi import plant
from acsflow.fdi.observers.detectors import DETECTOR_DIR, MODELS_DIR, Detector, known, of_file
from acsflow.fdi.observers.model import load_model
from acsflow.fdi.scenarios import datasets
from acsflow.fdi.studies import envelope_detectors, replays

GAIN_TOL = 0.05
"""|gain − 1| over the envelope's sustained loads (issue #15: within 5 % of k_t·G_d)."""


def test_the_sampled_set_spans_the_envelope_and_never_uses_the_studies_seeds():
    cs = datasets.cases("envelope_sampled")
    spec = datasets.SETS["envelope_sampled"]
    assert not {c["seed"] for c in cs} & {1, 2, 3, 4}  # design, unseen, fault runs
    for axis in plant.AXES:
        mine = [c for c in cs if c["axis"] == axis]
        assert len(mine) == spec["runs_per_axis"] * len(spec["seeds"])
    speeds = np.array([c["omega0"] for c in cs])
    loads = np.array([c["bias"] for c in cs])
    temps = np.array([c["temperature_c"] for c in cs])
    assert (speeds < 0).any() and (speeds > 0).any()
    assert np.all((np.abs(speeds) >= 5.0) & (np.abs(speeds) <= 60.0))
    assert loads.min() < -5e-5 and loads.max() > 5e-5 and np.abs(loads).max() <= 1e-4
    assert temps.min() < 10.0 and temps.max() > 30.0 and np.all((temps >= 0) & (temps <= 40))
    with pytest.raises(ValueError, match="unknown axis 'spin'"):
        datasets.sampled_records("envelope_sampled", "spin")


@pytest.mark.parametrize("axis", plant.AXES)
def test_the_committed_network_is_the_thesis_structure_on_the_sampled_set(axis):
    m = load_model(Detector.named("atdnn_envelope").model_of(axis))
    assert m.layers == (6, 3, 1) and m.exo_input == "referenced" and m.biases is None
    assert sum(w.size for w in m.weights) == sum(d.size for d in m.delays) == 33
    assert m.meta["data_set"]["name"] == "envelope_sampled"
    thesis = load_model(Detector.named("atdnn").model_of(axis))
    assert thesis.meta["data_set"]["name"] == "thesis"  # the thesis network is untouched


@pytest.mark.parametrize("axis", plant.AXES)
def test_steady_gain_is_kt_gd_over_the_envelope(axis):
    """Sustained loads ±5e-5, ±1e-4 N·m held 200 min at ±5..60 rad/s, 0-40 degC."""
    g = envelope_detectors.steady_gain("atdnn_envelope", axis)
    assert np.all(np.abs(g - 1.0) < GAIN_TOL), (g.min(), g.max())
    thesis = envelope_detectors.steady_gain("atdnn", axis, samples=400)
    assert thesis.max() < 0.6  # what the issue measured of the thesis network


@pytest.mark.parametrize("axis", plant.AXES)
def test_gain_on_a_held_out_load_and_operating_point(axis):
    """A load, speed and temperature on no grid (7.3e-5 N·m, −41 rad/s, 11 degC): the
    recurrent estimate settles on the healthy wheel's torque."""
    kg, n = plant.torque_per_volt(), 2000
    for load in (7.3e-5, -2.7e-5):
        w = np.full((1, n), -41.0)
        u = plant.friction_trim_v(w, 11.0) + load / kg
        tau = np.full((1, n), -load)
        tele = {"command": u, "clipped": u, "torque": tau, "speed": w, "setpoint": 0 * u}
        r = replays.detector("atdnn_envelope", axis, tele, [11.0])["residual"]
        gain = (tau - r)[0, -1] / -load
        assert abs(gain - 1.0) < GAIN_TOL, (load, gain)


def test_the_name_resolves_to_its_files_and_diagram():
    det = Detector.named("atdnn_envelope")
    assert known("atdnn_envelope") and known("atdnn_envelope&linear")
    assert det.file == os.path.join(DETECTOR_DIR, "atdnn_envelope.yaml")
    assert det.model_of("pitch") == os.path.join(MODELS_DIR, "pitch_envelope.npz")
    assert of_file("models/roll_envelope.npz") == "atdnn_envelope"
    assert of_file("models/roll.npz") == "atdnn" and of_file("x/yaw_gru.npz") == "gru"
    for axis in plant.AXES:
        assert os.path.isfile(os.path.join(MODELS_DIR, f"{axis}_envelope_thresholds.npz"))
    with pytest.raises(ValueError, match=r"nowhere/yaw_envelope\.npz: no such model file"):
        Detector.named("atdnn_envelope", "nowhere").model_of("yaw")


@pytest.mark.slow
def test_in_the_slot_it_reads_the_clipped_command_and_declares_a_fault(tmp_path):
    """diagrams/fdi/axis.yaml with the detector in its slot (committed curves): the
    ATDNNObserver is fed by the clipped command's reference; 8 -> 3 V at 60 min is declared
    after the 20-min persistence, the fault-free run raises no flag (110 min, yaw, 5 deg)."""
    from acsflow.fdi.registry import REGISTRY
    from acsflow.fdi.studies import one_axis
    from acsflow.runtime.loader import load_diagram

    det = Detector.named("atdnn_envelope")
    curves = os.path.join(MODELS_DIR, "yaw_envelope_thresholds.npz")
    flat = load_diagram(one_axis.DIAGRAM, REGISTRY, [det.overrides("yaw", curves)],
                        duration=60.0)
    assert flat.nodes["detect/observer"].block.__name__ == "ATDNNObserver"
    assert "detect/reference" in flat.nodes
    cases = [one_axis.case("yaw", 5.0, 25.0, 7, None),
             one_axis.case("yaw", 5.0, 25.0, 7, ("vbus", 3.0), onset_min=60.0)]
    sw = one_axis.run(cases, "slot_test", det, "yaw", curves, duration_s=110 * 60.0,
                      cache_dir=str(tmp_path), progress=False)
    first = one_axis.decided(sw).first_flag_min()
    assert not np.isfinite(first[0]), first
    assert 80.0 <= first[1] <= 90.0, first
