"""The per-axis PID designs meet the thesis specs (section 2.2.5), linear and nonlinear.

Specs: overshoot < 20 %, 5 % settling within 30 s, steady-state error < 0.2 deg under the
5.68e-5 N*m disturbance. Gains are read from diagrams/acs.yaml (acsflow design-pid). The
nonlinear check is diagrams/axis.yaml (full wheel, +-5 V clip, trimmed start) for steps of
+2.5, +5, +7.5 and -5 deg on each axis, all twelve in one batched run. Mind
reaction_wheel.md 1.7: derivative on error is only the linear design model; the clipped loop
behaves like derivative on measurement, so both linear forms are checked. The random
disturbance (held 0.1 s) is on; its e_ss is the largest |error| over the last 30 s.
"""

from __future__ import annotations

import math
import os

import pytest
import yaml
from plant_helpers import DIAGRAMS, run_diagram

from acsflow import design_pid

AXES = {"roll": 17.0, "pitch": 15.0, "yaw": 22.0}
SETPOINTS = (2.5, 5.0, 7.5, -5.0)


def gains(axis):
    with open(os.path.join(DIAGRAMS, "acs.yaml")) as fh:
        p = yaml.safe_load(fh)["parameters"]
    return p[f"{axis}_kd"], p[f"{axis}_z1"], p[f"{axis}_z2"]


@pytest.mark.parametrize("axis", AXES)
def test_linear_loop_meets_specs(axis):
    kd, z1, z2 = gains(axis)
    fig = design_pid.linear_figures(AXES[axis], kd, z1, z2)
    print(f"{axis}: on error {fig['error']}, on measurement {fig['measurement']}, "
          f"e_ss {fig['ess_deg']:.3f} deg, kd {kd} < bound {fig['kd_bound']:.1f}")
    for form in ("error", "measurement"):
        overshoot, settling = fig[form]
        assert overshoot < 20.0 and settling <= 30.0, form
    assert fig["ess_deg"] < 0.2
    assert fig["ess_deg"] == pytest.approx(fig["ess_formula_deg"], rel=1e-6)  # eq 2.41
    assert kd < fig["kd_bound"]  # eq 2.43 (K_d negative: beyond the bound in magnitude)


def test_nonlinear_loop_meets_specs_on_every_axis():
    scen = []
    for axis, inertia in AXES.items():
        kd, z1, z2 = gains(axis)
        scen += [{"inertia": inertia, "kd": kd, "z1": z1, "z2": z2, "setpoint_deg": sp,
                  "log_s": 0.1, "seed": 11} for sp in SETPOINTS]
    res = run_diagram(os.path.join(DIAGRAMS, "axis.yaml"), scen, duration=75.0)
    t, ang = res.time, res["body.angle"]
    b = 0
    failures = []
    for axis in AXES:
        for sp in SETPOINTS:
            over, settle, ess = design_pid.step_figures(t, ang[:, b], math.radians(sp))
            speed = res["wheel.speed"][:, b]
            print(f"{axis:5s} {sp:+4.1f} deg: overshoot {over:4.1f} %, settling {settle:5.1f} s, "
                  f"e_ss {ess:.3f} deg, wheel {speed.min():6.1f}..{speed.max():5.1f} rad/s")
            if not (over < 20.0 and settle <= 30.0 and ess < 0.2):
                failures.append((axis, sp, over, settle, ess))
            b += 1
    assert not failures
