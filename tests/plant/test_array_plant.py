"""Wheel arrays in closed loop and as a gyrostat (diagrams/arrays/, docs/recovery.md)."""

from __future__ import annotations

import os

import numpy as np
from plant_helpers import DIAGRAMS

from acsflow.blocks.array import ArrayProjection
from acsflow.blocks.body import Body3Axis
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.integrators import rk4

ARRAYS = os.path.join(DIAGRAMS, "arrays")
S = 1.0 / np.sqrt(3.0)
SKEW = [[1.0, 0.0, 0.0, S], [0.0, 1.0, 0.0, S], [0.0, 0.0, 1.0, S]]
J = 0.0077
# acs.yaml's logged signals and their names in acs_array3.yaml
SAME = {"body.angle": "body.angle", "body.rate": "body.rate", "setpoint.y": "setpoint.y",
        "command.y": "pids.command", "torque.y": "torque.y", "command_avg.y": "command_avg.y",
        "torque_avg.y": "torque_avg.y", "wheel_speed.y": "wheel_speed.y",
        "wheel_current.y": "wheel_current.y", "v_bus.y": "v_bus.y", "i_max.y": "i_max.y",
        "clipped_avg.y": "clipped_avg.y", "body.error": "body.error",
        "body.momentum": "body.momentum", "dump.torque": "dump.torque"}


def _rotate(q, v):
    """v from body to inertial axes: q ⊗ (0, v) ⊗ q* (q scalar first, unit)."""
    q0, qv = q[0], q[1:]
    t = 2.0 * np.cross(qv, v)
    return v + q0 * t + np.cross(qv, t)


def test_torque_free_skewed_array_conserves_total_momentum():
    """3 orthogonal + 1 skewed wheel, spinning (25, −20, 30, 15 rad/s) and driven by internal
    motor torques (sinusoids, ±2e-3 N·m), on a tumbling body, no external torque, 1000 s:
    the inertial total momentum R(q)·(I·ω + G·J·Ω) stays fixed to 1e-10 relative while the
    wheels trade 0.1 N·m·s with the body. Body3Axis and ArrayProjection's kernels, RK4."""
    body = BlockHarness(Body3Axis, rate0=[0.01, -0.02, 0.015])
    pb = Body3Axis.ParamTuple(*[body.arrays[q.name][0] for q in Body3Axis.params])
    proj = BlockHarness(ArrayProjection, axes=SKEW)
    pg = ArrayProjection.ParamTuple(*[proj.arrays[q.name][0] for q in ArrayProjection.params])
    amp, freq = np.array([2e-3, -1.5e-3, 1e-3, 2e-3]), np.array([0.011, 0.007, 0.013, 0.005])

    def to_body(v):
        return ArrayProjection.output(0.0, None, ArrayProjection.InputTuple(u=v), pg)[0]

    def f(t, xs):
        xb, omega = xs
        tau = amp * np.sin(freq * t)  # motor torques on the wheels, J·dΩ/dt
        u = Body3Axis.InputTuple(torque=to_body(-tau), wheel_momentum=to_body(J * omega),
                                 disturbance=np.zeros(3), setpoint=np.zeros(3))
        return [np.array(Body3Axis.derivative(t, xb, u, pb)), tau / J]

    def inertial(xs):
        xb, omega = xs
        q = xb[:4] / np.linalg.norm(xb[:4])
        return _rotate(q, np.array([17.0, 15.0, 22.0]) * xb[4:] + to_body(J * omega))

    xs = [body.initial_state(), np.array([25.0, -20.0, 30.0, 15.0])]
    h0, dt = inertial(xs), 0.05
    omega0, drift = xs[1].copy(), 0.0
    for k in range(20000):
        xs = rk4.step(f, k * dt, xs, dt)
        if k % 1000 == 999:
            drift = max(drift, np.linalg.norm(inertial(xs) - h0) / np.linalg.norm(h0))
    print(f"inertial momentum drift {drift:.2e} relative")
    assert drift < 1e-10
    assert J * np.max(np.abs(xs[1] - omega0)) > 0.05  # the wheels did trade momentum


def _run(name, duration, dt, **sets):
    """A short interpreted run (no compile) at a coarse base step (the wheel's driver lag is
    discretised exactly, so the loop behaves alike; the diagrams' dt is 0.01 s)."""
    import acsflow.api as af

    d = af.load(os.path.join(DIAGRAMS if name == "acs.yaml" else ARRAYS, name))
    return d.set(dt=dt, log_s=1.0, **sets).simulate(duration=duration, backend="interpreted")


def test_orthogonal_array_is_acs_yaml_bit_for_bit():
    """acs_array3.yaml (G = I, recovery idle) against diagrams/acs.yaml: every logged signal
    equal, bit for bit, through a setpoint change, a bus fault and a current fault."""
    common = dict(roll_changes_min=[0.4], roll_changes_deg=[-1.0], yaw_changes_min=[0.6],
                  yaw_changes_deg=[7.0])
    a = _run("acs.yaml", 60.0, dt=0.1, roll_vbus_faults=[[0.1, 0.5, 3.0]],
             yaw_current_faults=[[0.2, 0.9, 0.3]], **common)
    b = _run("acs_array3.yaml", 60.0, dt=0.1, w1_vbus_faults=[[0.1, 0.5, 3.0]],
             w3_current_faults=[[0.2, 0.9, 0.3]], **common)
    for old, new in SAME.items():
        assert np.array_equal(np.asarray(a[old]), np.asarray(b[new])), (old, new)
    assert np.max(np.abs(np.asarray(a["wheel_current.y"]))) > 0.9  # the loop was exercised


def test_pyramid_holds_pointing_with_a_wheel_out():
    """4-wheel pyramid, wheel 2 at 0.15 A from 6 s (below its friction: it sheds its
    momentum), declared at 24 s and taken out: the accommodation (ShortfallCompensation)
    has the three others deliver its deficit from the first step, before the declaration:
    every body axis within 0.1 deg (recovery off: above 1 deg); wheel 2 is short from the
    onset and its weight is 0 from the declaration."""
    sets = dict(angle0=list(np.radians([2.5, -5.0, 5.0])),
                w2_current_faults=[[0.1, 100.0, 0.15]], declarations=[[0.4, 100.0, 2]])
    r = _run("acs_array4.yaml", 90.0, dt=0.1, **sets)
    t = np.asarray(r.time)
    point = np.degrees(np.asarray(r["pointing.pointing"]))[:, 0]
    weight = np.asarray(r["recovery.weight"])[:, 0]
    assert np.all(weight[t >= 36.0, 1] == 0.0) and np.all(weight[t < 24.0] == 1.0)
    short = np.asarray(r["accommodation.short"])[:, 0]
    assert np.all(short[(t > 7.0) & (t < 24.0), 1] == 1.0) and np.all(short[t < 6.0] == 0.0)
    assert point.max() < 0.1
    off = np.degrees(np.asarray(_run("acs_array4.yaml", 90.0, dt=0.1, recovery=False,
                                     **sets)["pointing.pointing"]))[:, 0]
    assert off.max() > 1.0
    assert point[t < 6.0].max() < 0.05  # held before the fault
    speed = np.asarray(r["wheel_speed.y"])[:, 0]
    assert speed[-1, 1] < 12.0  # wheel 2 ran down (it cannot hold its friction)
    assert np.max(np.abs(speed[:, [0, 2, 3]])) < 60.0
