"""The coupled three-axis plant under a wheel that cannot follow its command (docs/plant.md).

Slow (a cold compile of the three-axis diagram): run with ``-m slow`` or ACSFLOW_SLOW=1.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from plant_helpers import DIAGRAMS

SETPOINT_DEG = np.array([2.5, -5.0, 5.0])  # acs.yaml's setpoints; the body starts there
ONSET_MIN, REMOVAL_MIN = 2.0, 20.0


@pytest.mark.slow
def test_rate_damping_stops_the_drift_and_holds_the_healthy_axes(request):
    """Yaw wheel 1 -> 0.3 A (below its friction at 25 rad/s: it sheds ~0.058 N·m·s into the
    body). With the dump's rate term the yaw drift stops near the closed form's ~9.5 deg
    and roll/pitch stay within 1 deg; without it (dump_damping = 0) yaw runs away."""
    if "slow" not in (request.config.getoption("-m") or "") and not os.environ.get("ACSFLOW_SLOW"):
        pytest.skip("slow (a cold compile of acs.yaml): run with -m slow or ACSFLOW_SLOW=1")
    import acsflow.api as af
    from acsflow.fdi.studies.attitude import error_deg

    d = (af.load(os.path.join(DIAGRAMS, "acs.yaml"))
         .set(angle0=list(np.radians(SETPOINT_DEG)),
              yaw_current_faults=[[ONSET_MIN, REMOVAL_MIN, 0.3]])
         .batch(dump_damping=[0.03, 0.0]))
    r = d.simulate(duration=(REMOVAL_MIN + 10.0) * 60.0)
    t = np.asarray(r.time) / 60.0
    err = np.abs(error_deg(r["body.angle"], r["setpoint.y"]))  # (T, B, 3)
    during = (t >= ONSET_MIN) & (t < REMOVAL_MIN)
    damped, free = err[:, 0], err[:, 1]
    print("max error during the fault, damped:", damped[during].max(0).round(2),
          "undamped:", free[during].max(0).round(2))
    assert 4.0 < damped[during, 2].max() < 12.0        # stopped near the closed form
    assert damped[during, :2].max() < 1.0              # the healthy axes held
    assert damped[t >= REMOVAL_MIN + 5.0].max() < 0.1  # recovered after the removal
    assert free[during, 2].max() > 90.0                # without the rate term: runaway
    assert np.all(np.abs(np.asarray(r["wheel_speed.y"])[:, 0]) < 66.5)  # below top speed
