"""The section 4.2 pattern diagrams: rows as patterns.yaml lists them. The F1 run's
attitude in its settled, fault-free stretches: tests/fdi/test_fdi_run.py."""

from __future__ import annotations

import os

import pytest
import yaml
from plant_helpers import DIAGRAMS

from acsflow.fdi.reports.compare import THESIS_DIR

PATTERNS = os.path.join(THESIS_DIR, "patterns.yaml")  # $ACSFLOW_THESIS_TABLES
F2_2_VBUS = 3.0       # F2-2's target voltage, not given by the thesis (see F2.yaml)


def params(name):
    with open(os.path.join(DIAGRAMS, "patterns", f"{name}.yaml")) as fh:
        return yaml.safe_load(fh)["parameters"]


@pytest.mark.skipif(not os.path.isfile(PATTERNS), reason="thesis tables not available")
@pytest.mark.parametrize("name", ["F1", "F2"])
def test_pattern_rows_match_patterns_yaml(name):
    with open(PATTERNS) as fh:
        ref = yaml.safe_load(fh)["patterns"][name]
    p = params(name)
    seg = ref["setpoints"]
    assert p["setpoint_deg"] == seg[0]["angle_deg"] and seg[0]["start_min"] == 0
    assert p["changes_min"] == [s["start_min"] for s in seg[1:]]
    assert p["changes_deg"] == [s["angle_deg"] for s in seg[1:]]
    for kind, key in (("vbus", "yaw_vbus_faults"), ("current", "yaw_current_faults")):
        want = sorted([f["onset_min"], f["removal_min"],
                       f["to"] if f["to"] is not None else F2_2_VBUS]
                      for f in ref["faults"] if f["kind"] == kind)
        assert sorted(p[key]) == want, key
    assert all(p[f"{a}_{k}_faults"] == [] for a in ("roll", "pitch") for k in ("vbus", "current"))
