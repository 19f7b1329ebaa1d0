"""The section 4.2 pattern diagrams: rows as patterns.yaml lists them, and (slow) the F1 run.

The slow test runs ``acsflow run diagrams/patterns/F1.yaml --out f1.npz`` (3000 min, three
axes, 18M base steps: compiled backend only) and checks that in the fault-free stretches,
once settled after each setpoint change, each axis stays within 0.2 deg of its setpoint.
It runs when runtime/compiled.py exists and slow tests are asked for (``-m slow`` or
ACSFLOW_SLOW=1).
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import yaml
from plant_helpers import DIAGRAMS, ROOT

from acsflow.fdi.reports.compare import THESIS_DIR

PATTERNS = os.path.join(THESIS_DIR, "patterns.yaml")  # $ACSFLOW_THESIS_TABLES
SETTLE_MIN = 5.0      # after a setpoint change
RECOVER_MIN = 60.0    # after a fault's removal (a non-compensable fault lets the body drift)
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


def stretches_ok(t_min, angle, setpoint, changes, faults):
    """Max |error| (deg) where settled and fault-free."""
    mask = t_min >= SETTLE_MIN
    for c in changes:
        mask &= ~((t_min >= c) & (t_min < c + SETTLE_MIN))
    for onset, removal, _ in faults:
        mask &= ~((t_min >= onset) & (t_min < removal + RECOVER_MIN))
    return float(np.degrees(np.max(np.abs(angle[mask] - setpoint[mask])))), mask


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isfile(os.path.join(ROOT, "runtime", "compiled.py")),
                    reason="needs the compiled backend")
def test_f1_runs_and_holds_attitude_when_fault_free(tmp_path, request):
    if "slow" not in (request.config.getoption("-m") or "") and not os.environ.get("ACSFLOW_SLOW"):
        pytest.skip("slow (issue 3; minutes of cold numba compile): run with -m slow or "
                    "ACSFLOW_SLOW=1")
    out = tmp_path / "f1.npz"
    done = subprocess.run([sys.executable, "-m", "acsflow", "run",
                           os.path.join(DIAGRAMS, "patterns", "F1.yaml"), "--out", str(out),
                           "--quiet"], capture_output=True, text=True, timeout=3600)
    print(done.stdout, done.stderr)
    assert done.returncode == 0
    check_f1(str(out))


def check_f1(path):
    from acsflow.runtime.results import Results

    res = Results.load(path)
    p = params("F1")
    t_min = res.time / 60.0
    assert t_min[-1] == pytest.approx(3000.0)
    angle, setpoint = res["acs.angle"][:, 0], res["acs.setpoint"][:, 0]
    assert np.all(np.isfinite(angle))
    worst = {}
    for i, axis in enumerate(("roll", "pitch", "yaw")):
        faults = p[f"{axis}_vbus_faults"] + p[f"{axis}_current_faults"]
        err, mask = stretches_ok(t_min, angle[:, i], setpoint[:, i], p["changes_min"], faults)
        worst[axis] = err
        full = np.degrees(np.max(np.abs(angle[:, i] - setpoint[:, i])[t_min >= SETTLE_MIN]))
        print(f"{axis}: max |error| {err:.4f} deg over {mask.mean():.0%} of the run "
              f"(settled, fault-free); {full:.3f} deg over everything after {SETTLE_MIN:g} min")
    assert all(e < 0.2 for e in worst.values()), worst


if __name__ == "__main__":  # check an existing run: python tests/plant/test_patterns.py f1.npz
    check_f1(sys.argv[1])
