"""Bus-voltage and current-limit faults (reaction_wheel.md 1.4, 1.5, 1.7).

Wheel alone at a held speed (rotor inertia 1e6 kg*m^2) with the fixed trim command: the
motor torque lost to a V_bus fault is largest at 8 -> 2 V, then 3 V, 0 V, 0.5 V, 4 V, and zero
at 5 V (the thesis's detection-speed order). In closed loop (axis.yaml, fault at t = 0.5 min)
the PID makes up the loss, so the shift of the steady command voltage follows the same order.
"""

from __future__ import annotations

import os

import numpy as np
from plant_helpers import DIAGRAMS, GD, KT, run_diagram, trim

ORDER_V = (2.0, 3.0, 0.0, 0.5, 4.0)  # largest loss first
HELD = {"wheel/rotor.wheel_inertia": 1.0e6, "wheel/bearing.noise_scale": 0.0}


def test_vbus_fault_torque_loss_order_held_wheel(held_wheel):
    volts = (8.0, 5.0, *ORDER_V)
    scen = [dict(HELD, command=trim(25.0), vbus=[[0.0, 1e9, v]]) for v in volts]
    res = run_diagram(held_wheel, scen, duration=5.0)
    current = res["wheel.current"][-1]
    lost = KT * (current[0] - current)  # motor torque lost against 8 V, N*m
    print("V_bus  current (A)  torque lost (N*m)")
    for v, i, d in zip(volts, current, lost, strict=True):
        print(f"{v:5.1f}  {i:.4f}       {d:.3e}")
    assert abs(current[0] - trim(25.0) * GD) < 1e-6  # 8 V: the trim current, 0.400 A
    assert abs(lost[1]) < 1e-9                      # 5 V: headroom positive, no effect
    ordered = lost[2:]
    assert np.all(np.diff(ordered) < 0) and ordered[-1] > 0


def test_vbus_fault_command_shift_order_closed_loop():
    volts = (8.0, 5.0, *ORDER_V)
    scen = [{"setpoint_deg": 0.0, "vbus_faults": [[0.5, 1e9, v]], "disturbance.sigma": 0.0,
             "log_s": 1.0} for v in volts]
    res = run_diagram(os.path.join(DIAGRAMS, "axis.yaml"), scen, duration=90.0)
    t, cmd = res.time, res["pid.command"]
    before = cmd[(t >= 20) & (t < 30)].mean(axis=0)
    after = cmd[t >= 80].mean(axis=0)
    shift = after - before
    angle = np.degrees(np.abs(res["body.angle"][t >= 80]).max(axis=0))
    print("V_bus  command before -> after (V)  shift   |angle| late (deg)")
    for v, b0, a, s, e in zip(volts, before, after, shift, angle, strict=True):
        print(f"{v:5.1f}  {b0:.3f} -> {a:.3f}           {s:+.3f}  {e:.4f}")
    assert abs(shift[0]) < 1e-3 and abs(shift[1]) < 1e-3
    ordered = shift[2:]
    assert np.all(np.diff(ordered) < 0) and ordered[-1] > 1e-3


def test_current_limits_bind_only_at_0_3_amp(held_wheel):
    speeds, limits = (20.0, 25.0, 30.0), (0.3, 0.5, 0.6)
    scen = [dict(HELD, omega0=w, command=trim(w), imax=[[0.0, 1e9, a]])
            for w in speeds for a in limits]
    res = run_diagram(held_wheel, scen, duration=2.0)
    current = res["wheel.current"][-1].reshape(len(speeds), len(limits))
    for i, w in enumerate(speeds):
        need = trim(w) * GD
        print(f"omega {w:4.1f} rad/s: needs {need:.3f} A; with limits {limits}: "
              f"{np.round(current[i], 4).tolist()}")
        assert abs(current[i, 0] - 0.3) < 1e-9 and need > 0.3         # 0.3 A binds
        np.testing.assert_allclose(current[i, 1:], need, rtol=1e-9)    # 0.5, 0.6 A never do
