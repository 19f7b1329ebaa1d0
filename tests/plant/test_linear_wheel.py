"""The wheel in its linear regime matches eq 2.13, F_w(s) = -G_d k_t J s/(J s + tau_v)."""

from __future__ import annotations

import control as ct
import numpy as np
from plant_helpers import GD, KT, TAU_V, J, run_diagram, trim

STEPS_V = (0.1, -0.1, 0.3, -0.3)  # small command steps around the 25 rad/s trim


def test_command_to_reaction_torque_matches_eq_2_13(held_wheel):
    t_step = 5.0
    # scenario 0 has no step: its (tiny) start-up transient of the driver current is the
    # baseline, subtracted from the others (the linear model is in deviations from the trim)
    scen = [{"command": trim(25.0), "step": dv, "step_time": t_step,
             "wheel/bearing.noise_scale": 0.0} for dv in (0.0, *STEPS_V)]
    res = run_diagram(held_wheel, scen, duration=60.0)
    t = res.time
    s = ct.tf("s")
    fw = -GD * KT * J * s / (J * s + TAU_V)
    after = t >= t_step + 0.05  # the driver picks the step up one base step later (0.5 ms lag)
    base = res["wheel.torque"][:, 0]
    settled = (t >= 1.0) & (t < t_step)
    assert np.max(np.abs(base[settled])) < 0.02 * GD * KT * min(map(abs, STEPS_V))
    for b, dv in enumerate(STEPS_V, start=1):
        torque = res["wheel.torque"][:, b] - base
        u = np.where(t >= t_step, dv, 0.0)
        lin = ct.forced_response(fw, T=t, U=u).outputs
        err = np.max(np.abs(torque[after] - lin[after])) / np.max(np.abs(lin))
        speed = res["wheel.speed"][:, b]
        print(f"dV = {dv:+.1f} V: peak {np.max(np.abs(lin)):.3e} N*m, max deviation "
              f"{100 * err:.3f} % of peak, wheel speed {speed.min():.2f}-{speed.max():.2f} rad/s")
        assert err < 0.01
