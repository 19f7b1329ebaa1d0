"""Scenario files: loading, errors naming file/line/key, ragged batches (the pattern rule:
tests/fdi/test_file_params.py)."""

import os
import textwrap

import numpy as np
import pytest

from acsflow.blocks.environment import FaultSchedule, SetpointSchedule
from acsflow.fdi.registry import REGISTRY
from acsflow.fdi.scenarios import files as scenario_files
from acsflow.fdi.scenarios import parameters
from acsflow.fdi.studies.three_axis import SCENARIO_DIAGRAM
from acsflow.fdi.vocabulary import Fault
from acsflow.runtime.errors import DiagramError
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.manifest import REPO

EXAMPLE = os.path.join(REPO, "diagrams", "scenarios", "mixed.yaml")


def write(tmp_path, text):
    path = tmp_path / "s.yaml"
    path.write_text(textwrap.dedent(text).lstrip())
    return str(path)


def test_example_becomes_parameters_and_truth():
    sf = scenario_files.load(EXAMPLE)
    assert [s.name for s in sf.scenarios] == ["roll_two_bus_drops", "pitch_current_yaw_bus",
                                              "healthy"]
    first = sf.scenarios[0]
    p = parameters.acs(first, sf.duration_min, "acs.")
    assert p["acs.roll_vbus_faults"] == [[100.0, 180.0, 3.0], [400.0, 480.0, 2.0]]
    assert p["acs.pitch_vbus_faults"] == []
    assert p["acs.roll_changes_min"] == [300.0]
    assert p["acs.pitch_changes_min"] == []
    assert p["acs.roll_omega0"] == 22.0
    assert p["roll_temperature_c"] == 30.0
    assert p["acs.pitch_omega0"] == 25.0  # not given: Table 2.3's 25 rad/s
    assert p["seed"] == 1
    assert first.faults == (Fault("roll", "vbus", 3.0, 100.0, 180.0),
                            Fault("roll", "vbus", 2.0, 400.0, 480.0))
    assert sf.scenarios[2].faults == ()


def test_one_batch_takes_fault_and_setpoint_lists_of_any_length():
    sf = scenario_files.load(EXAMPLE)
    flat = load_diagram(SCENARIO_DIAGRAM, REGISTRY, [parameters.acs(s, sf.duration_min, "acs.")
                                                     for s in sf.scenarios], duration=60.0)
    assert flat.simulation.seeds == (1, 2, 3)
    node = flat.nodes["acs/faults_roll"]
    assert [len(p["vbus_faults"]) for p in node.params] == [2, 0, 0]


def test_fault_schedule_pads_ragged_rows_with_faults_that_never_start():
    h = BlockHarness(FaultSchedule, scenarios=[
        {"vbus_faults": [[1, 2, 3.0], [3, 4, 5.0]]}, {"vbus_faults": []},
        {"vbus_faults": [[0, 10, 6.0]]}])
    assert h.arrays["vbus_faults"].shape == (3, 2, 3)
    got = [np.ravel(h.outputs(t)["v_bus"]) for t in (90.0, 210.0, 330.0)]
    # t = 1.5, 3.5, 5.5 min: the first row, the second, none of scenario 0; never in 1
    np.testing.assert_array_equal(got, [[3.0, 8.0, 6.0], [5.0, 8.0, 6.0], [8.0, 8.0, 6.0]])
    s = BlockHarness(SetpointSchedule, scenarios=[
        {"times_min": [1.0], "angles_deg": [4.0], "initial_deg": 2.0},
        {"times_min": [], "angles_deg": [], "initial_deg": 3.0}])
    np.testing.assert_allclose(np.degrees(np.ravel(s.outputs(120.0)["angle"])), [4.0, 3.0])


@pytest.mark.parametrize("body,where,what", [
    ("  - name: a\n    faults:\n      yaw: [{kind: bus, onset_min: 1, removal_min: 2, value: 3}]\n",
     ":8: scenarios[0].faults.yaw[0]", "kind must be one of vbus, current"),
    ("  - name: a\n    setpoints:\n      roll: [[5, 3.0]]\n",
     ":8: scenarios[0].setpoints.roll", "the first at t = 0"),
    ("  - name: a\n    wheels:\n      yaw: {omega: 20}\n",
     ":8: scenarios[0].wheels.yaw.omega", "one of omega0, temperature_c"),
    ("  - name: a\n    faults:\n      z: []\n", ":8: scenarios[0].faults.z", "unknown axis"),
])
def test_a_bad_entry_is_one_line_naming_file_line_and_key(tmp_path, body, where, what):
    path = write(tmp_path, "schema: 1\nduration_min: 60\n# x\n# y\nscenarios:\n" + body)
    with pytest.raises(DiagramError) as err:
        scenario_files.load(path)
    lines = str(err.value).splitlines()
    assert len(lines) == 1 and lines[0].startswith(path + where) and what in lines[0]
