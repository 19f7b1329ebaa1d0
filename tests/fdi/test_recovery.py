"""Array scenario files (``array:``, per-wheel sections, total loss) and the recovery
campaign's scoring on records whose answers are known by construction."""

import os
import textwrap

import numpy as np
import pytest

from acsflow.fdi.registry import REGISTRY
from acsflow.fdi.scenarios import files as scenario_files
from acsflow.fdi.scenarios import parameters
from acsflow.fdi.studies import recovery
from acsflow.fdi.vocabulary import Fault
from acsflow.runtime.errors import DiagramError
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.manifest import REPO

EXAMPLE = os.path.join(REPO, "diagrams", "scenarios", "pyramid.yaml")


def write(tmp_path, text):
    path = tmp_path / "s.yaml"
    path.write_text(textwrap.dedent(text).lstrip())
    return str(path)


def test_pyramid_example_names_the_array_and_its_wheels():
    """The committed example runs on pyramid4_fdi.yaml, wheels w1..w4; the loss is a V_bus 0
    fault never removed, written as a row removed after the run's end; the parameters load
    into the array diagram (every key is one of its parameters)."""
    sf = scenario_files.load(EXAMPLE)
    assert sf.array == scenario_files.ARRAYS["pyramid4"]
    assert sf.wheels == ("w1", "w2", "w3", "w4")
    lost = sf.scenarios[0]
    assert lost.faults == (Fault("w2", "loss", 0.0, 30.0),)
    cases = parameters.batch(sf.scenarios, parameters.acs, sf.duration_min, prefix="acs.")
    assert cases[0]["acs.w2_vbus_faults"] == [[30.0, sf.duration_min + 1.0, 0.0]]
    assert cases[0]["acs.yaw_changes_min"] == [40.0]
    assert cases[1]["w4_temperature_c"] == 35.0
    diagram = load_diagram(sf.array, REGISTRY, cases, 60.0)
    assert diagram.batch == 2


def test_array_file_errors_name_line_and_key(tmp_path):
    """An unknown array, a three-axis wheel name on an array, and a loss with a removal
    time are one line each, naming the file, its line and the key."""
    path = write(tmp_path, """
        schema: 1
        array: hexagon
        duration_min: 60
        scenarios:
          - name: a
        """)
    with pytest.raises(DiagramError) as exc:
        scenario_files.load(path)
    assert f"{path}:2: array:" in str(exc.value)
    path = write(tmp_path, """
        schema: 1
        array: pyramid4
        duration_min: 60
        scenarios:
          - name: a
            faults:
              roll: [{kind: vbus, onset_min: 1, removal_min: 2, value: 3}]
              w1: [{kind: loss, onset_min: 1, removal_min: 5}]
        """)
    with pytest.raises(DiagramError) as exc:
        scenario_files.load(path)
    text = str(exc.value)
    assert "s.yaml:7: scenarios[0].faults.roll: unknown wheel (of w1, w2, w3, w4)" in text
    assert "s.yaml:8: scenarios[0].faults.w1[0]: a loss is a mapping with exactly kind and " \
           "onset_min" in text
    three_axis = write(tmp_path, """
        schema: 1
        duration_min: 60
        scenarios:
          - name: a
            faults: {roll: [{kind: loss, onset_min: 1}]}
        """)
    with pytest.raises(DiagramError,
                       match=r"s.yaml:5: .*: kind loss \(a total wheel loss\) needs a wheel"):
        scenario_files.load(three_axis)


class FakeSweep(dict):
    """A sweep's logged signals (B, T, ...) with its sample times."""

    def __init__(self, time_s, **signals):
        super().__init__(signals)
        self.time_s = time_s


def test_scoring_counts_by_construction():
    """A w2 fault from ONSET_MIN (10) to REMOVAL_MIN (45) declared 0.3 min after the onset;
    w3 flagged at 20 min (while w2's fault acts: wrong wheel) and at 58 min (after the
    10-min grace window: a false alarm); the pointing 2 deg from the declaration to 16 min,
    then 0.05 deg: max 2 deg, recovered 16 - 10 = 6 min after the onset."""
    assert (recovery.ONSET_MIN, recovery.REMOVAL_MIN, recovery.GRACE_MIN) == (10, 45, 10)
    t_s = np.arange(1, 601) * 6.0
    t_min = t_s / 60.0
    flag = np.zeros((1, t_s.size, 4))
    flag[0, (t_min >= 10.25) & (t_min < 45.5), 1] = 1.0
    flag[0, (t_min >= 20.0) & (t_min < 21.0), 2] = 1.0
    flag[0, (t_min >= 58.0) & (t_min < 59.0), 2] = 1.0
    point = np.zeros((1, t_s.size, 3))
    point[0, :, 0] = np.radians(np.where((t_min >= 10.25) & (t_min < 15.95), 2.0, 0.05))
    ident = np.zeros((1, t_s.size, 4))
    sw = FakeSweep(t_s, **{"flag.y": flag, "acs.pointing": point, "identifiable.y": ident,
                           "v_bus.y": ident + 8.0, "i_max.y": ident + 1.0})
    run = recovery.Run("w2", "current large", "current", 0.05, "hold", True)
    s = recovery.score(run, t_min, 0, sw)
    assert s.declared_min == pytest.approx(10.3)
    assert (s.wrong_wheel, s.false_alarms) == (1, 1)
    assert s.max_pointing_deg == pytest.approx(2.0)
    assert s.at_declaration_deg == pytest.approx(2.0)
    assert s.recovered_min == pytest.approx(6.0)
    # healthy wheel-hours: outside the fault window + grace, on each of the 4 wheels
    outside = np.sum((t_min < 10.0) | (t_min > 55.0)) * 0.1 / 60.0
    assert s.healthy_hours == pytest.approx(4 * outside)


def test_slew_transients_are_masked():
    """In a slew run the SLEW_MASK_MIN after the commanded change do not count."""
    t_min = np.arange(1, 901) * 0.1
    run = recovery.Run("w1", "loss", "loss", 0.0, "slew", True)
    ok = recovery._masked(t_min, run)
    slew = recovery.SLEW_MIN
    assert not ok[(t_min >= slew) & (t_min < slew + 5.0)].any()
    assert ok[(t_min < slew) | (t_min >= slew + 5.0)].all()


def test_campaign_sizes():
    """The small campaign: 4 wheels x 7 classes x 2 profiles x recovery on/off + 4
    fault-free; the full one as its docstring says; no V_bus in the invalid 1-1.6 V band."""
    small, full = recovery.runs(), recovery.runs(full=True)
    assert len(small) == 4 * 7 * 2 * 2 + 4
    assert len(full) == 4 * 17 * 2 * 2 * 2 + 8
    assert not [r for r in full if r.kind == "vbus" and 1.0 <= r.value < 1.6]


def test_each_wheel_has_its_own_slot_and_its_flag_reaches_the_reconfiguration():
    """pyramid4_fdi.yaml: wheel k's detector reads wheel k's telemetry (component k of the
    6-s vectors) and its flag is component k of what the Reconfiguration reads."""
    diagram = load_diagram(scenario_files.ARRAYS["pyramid4"], REGISTRY)
    src = {(w.dst.path, w.dst.port): (w.src.path, w.src.port) for w in diagram.wires}
    for k, wheel in enumerate(recovery.WHEELS):
        letter = "abcd"[k]
        flag_src = src[("flag", letter)]
        assert flag_src[0].startswith(f"fdi_{wheel}/detect/"), flag_src
        observer = f"fdi_{wheel}/detect/observer"
        assert src[(observer, "torque")] == ("torque_avg_split", letter)
        assert src[(observer, "mean_speed")] == ("speed_avg_split", letter)
    assert src[("acs/flag_sum", "b")] == ("flag", "y")
    assert src[("acs/recovery", "flag")] == ("acs/flag_sum", "y")


def test_three_orthogonal_wheels_each_have_their_slot_and_their_flag_reaches_the_recovery():
    """acs_array3_fdi.yaml: wheel k's detector reads component k (x, y, z) of the 6-s
    vectors and of the setpoint (G = I: wheel k is body axis k); its flag and capability
    are component k of what the Reconfiguration reads."""
    path = os.path.join(REPO, "diagrams", "arrays", "acs_array3_fdi.yaml")
    diagram = load_diagram(path, REGISTRY)
    src = {(w.dst.path, w.dst.port): (w.src.path, w.src.port) for w in diagram.wires}
    for k, wheel in enumerate(("w1", "w2", "w3")):
        axis, letter = "xyz"[k], "abc"[k]
        assert src[("flag", letter)][0].startswith(f"fdi_{wheel}/detect/")
        assert src[("capability", letter)] == (f"fdi_{wheel}/identify", "capability")
        observer = f"fdi_{wheel}/detect/observer"
        assert src[(observer, "torque")] == ("torque_avg_split", axis)
        assert src[(observer, "mean_speed")] == ("speed_avg_split", axis)
        assert src[(f"fdi_{wheel}/identify", "speed")] == ("speed_avg_split", axis)
    assert src[("acs/flag_sum", "b")] == ("flag", "y")
    assert src[("acs/recovery", "capability")] == ("capability", "y")


def test_the_accommodation_sits_between_the_allocation_and_the_wheels():
    """pyramid4_fdi.yaml: the wheels (and the detectors' 6-s command telemetry) get the
    allocation's command plus ShortfallCompensation's, which reads the wheels' own current,
    reaction torque and speed and the command the wheels got; on with the recovery."""
    diagram = load_diagram(scenario_files.ARRAYS["pyramid4"], REGISTRY)
    src = {(w.dst.path, w.dst.port): (w.src.path, w.src.port) for w in diagram.wires}
    assert src[("acs/wheel_command", "a")] == ("acs/allocation", "command")
    assert src[("acs/wheel_command", "b")] == ("acs/accommodation", "command")
    for port in ("command_split", "command_int", "command_clip"):
        assert src[(f"acs/{port}", "u")] == ("acs/wheel_command", "y")
    assert src[("acs/accommodation", "command")] == ("acs/wheel_command", "y")
    for port, mux in (("current", "wheel_current"), ("torque", "torque"),
                      ("speed", "wheel_speed"), ("trim", "trim")):
        assert src[("acs/accommodation", port)] == (f"acs/{mux}", "y")
    assert src[("acs/accommodation", "weight")] == ("acs/recovery", "weight")
