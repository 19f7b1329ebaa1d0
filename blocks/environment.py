"""Scenario sources: external disturbance torque (eq 2.34), setpoint and fault schedules."""

from __future__ import annotations

import numpy as np

from acsflow.blocks._core import (
    Block,
    ListParam,
    Out,
    Param,
    Rate,
    RowsParam,
    ShapeOf,
    StateVar,
    TimesParam,
)


class Disturbance(Block):
    """External disturbance torque.  d = bias + A·sin(2π·t/T_orb + φ) + σ·w,  w ~ N(0, 1)

    Sampled and held every ``sample_s`` seconds. The thesis models the external disturbance
    as zero-mean Gaussian with standard deviation DIS = 5.68e-5 N*m (eq 2.34, the sum of the
    gravity-gradient, solar, magnetic and aerodynamic bounds), but gives no correlation time.
    **[R]** A new sample is drawn every ``sample_s`` seconds and held in between. This choice
    matters: with nothing dumping momentum, the wheel speed random-walks with a spread that
    grows with √sample_s (reaction_wheel.md 1.7). Beyond the thesis, a constant part
    ``bias`` (e.g. an unmodelled gravity-gradient or aerodynamic bias) and an orbital-period
    sinusoid of amplitude ``amplitude``, period ``orbit_period_s`` and phase ``phase``
    (**[R]** 5700 s, a 95-min low Earth orbit, the periodic part of the magnetic and
    gravity-gradient torques); both are 0 by default (the thesis). ``sigma`` may be a scalar
    or an array (e.g. three axes); the output has its shape, and ``bias``, ``amplitude`` and
    ``phase`` are each a single number or of sigma's shape. The held sample starts at 0 and
    the first draw is made at t = 0.

    Example
    -------
    ``disturbance: {type: Disturbance, params: {sigma: 5.68e-5, sample_s: 0.1, bias: 1e-5}}``
    """

    inputs = ()
    outputs = (
        Out("disturbance", ShapeOf("sigma"), "N*m", depends_on=(), doc="held disturbance torque"),
    )
    params = (
        Param("sigma", 5.68e-5, unit="N*m", kind="array", low=0.0, doc="standard deviation"),
        Param("sample_s", 0.1, unit="s", low=0.0, low_open=True, doc="hold time"),
        Param("bias", 0.0, unit="N*m", kind="array", doc="constant torque"),
        Param("amplitude", 0.0, unit="N*m", kind="array", doc="orbital sinusoid amplitude"),
        Param("orbit_period_s", 5700.0, unit="s", low=0.0, low_open=True,
              doc="orbital period [R]"),
        Param("phase", 0.0, unit="rad", kind="array", doc="orbital sinusoid phase"),
    )
    states = (StateVar("held", "N*m", 0.0, shape=ShapeOf("sigma"), doc="the held sample"),)
    rate = Rate.discrete("sample_s")
    noise = ShapeOf("sigma")

    @classmethod
    def check_values(cls, values):
        """bias, amplitude and phase: a single number each, or sigma's shape."""
        shape = np.shape(values["sigma"])
        for name in ("bias", "amplitude", "phase"):
            if np.ndim(values[name]) and np.shape(values[name]) != shape:
                return (f"{name} must be a single number or of sigma's shape {list(shape)}, "
                        f"got shape {list(np.shape(values[name]))}")
        return None

    @staticmethod
    def output(t, x, u, p):
        return (x,)

    @staticmethod
    def update(t, x, u, p, w):
        slow = p.bias + p.amplitude * np.sin(2.0 * np.pi * t / p.orbit_period_s + p.phase)
        return p.sigma * w + slow


class SetpointSchedule(Block):
    """Piecewise-constant setpoint.  θ_c = angles_deg[i]·π/180, last i with times_min[i] ≤ t/60

    Before the first switching time the output is ``initial_deg``. "Last" is by list order
    (write the times ascending). Entries beyond the shorter of the two lists are ignored.

    Example
    -------
    ``setpoint: {type: SetpointSchedule, params: {times_min: [0, 50], angles_deg: [5, -5]}}``
    """

    inputs = ()
    outputs = (Out("angle", (), "rad", depends_on=(), doc="setpoint angle"),)
    params = (
        TimesParam("times_min", [], unit="min", kind="array", doc="switching times"),
        ListParam("angles_deg", [], unit="deg", kind="array", doc="setpoints"),
        Param("initial_deg", 0.0, unit="deg", doc="setpoint before the first switch"),
    )
    rate = Rate.inherited()
    vectorized = False  # a loop over the schedule entries, one scenario at a time

    @staticmethod
    def output(t, x, u, p):
        times = p.times_min
        angles = p.angles_deg
        n = min(times.size, angles.size)
        t_min = t / 60.0
        value = p.initial_deg
        for i in range(n):
            if times[i] <= t_min:
                value = angles[i]
        return (value * (np.pi / 180.0),)


class FaultSchedule(Block):
    """Bus-voltage and current-limit faults.  v = min(active fault values), else nominal

    A fault row [onset_min, removal_min, value] is active for onset ≤ t/60 < removal.
    Overlapping faults are allowed; the most severe (minimum) active value wins, even if it
    is above nominal. With no active fault the output is the nominal value. An empty list
    means no faults. ``v_bus`` drives EMFTorqueLimiting, ``i_max`` MotorTorqueControl
    (reaction_wheel.md 1.5).

    Example
    -------
    ``faults: {type: FaultSchedule, params: {vbus_faults: [[50, 150, 2.0]]}}``
    """

    inputs = ()
    outputs = (
        Out("v_bus", (), "V", depends_on=(), doc="bus voltage"),
        Out("i_max", (), "A", depends_on=(), doc="motor current limit"),
    )
    params = (
        Param("v_bus_nominal", 8.0, unit="V", low=0.0, doc="nominal bus voltage"),
        Param("i_max_nominal", 1.0, unit="A", low=0.0, doc="nominal current limit"),
        RowsParam("vbus_faults", [], unit="1", kind="array", doc="[onset_min, removal_min, V]"),
        RowsParam("current_faults", [], unit="1", kind="array",
                  doc="[onset_min, removal_min, A]"),
    )
    rate = Rate.inherited()
    vectorized = False  # loops over the fault rows, one scenario at a time

    @classmethod
    def check_values(cls, values):
        """A fault value is a bus voltage or a current limit: never negative."""
        for name, what in (("vbus_faults", "V_bus"), ("current_faults", "i_max")):
            rows = np.asarray(values[name], float).reshape(-1, 3)
            if (rows[:, 2] < 0).any():
                bad = rows[rows[:, 2] < 0][0]
                return (f"{name}: the {what} of a fault row must be >= 0, got row "
                        f"[{bad[0]:g}, {bad[1]:g}, {bad[2]:g}]")
        return None

    @staticmethod
    def output(t, x, u, p):
        t_min = t / 60.0
        vf = p.vbus_faults  # rows [onset_min, removal_min, value]
        v = np.inf
        for k in range(vf.shape[0]):
            if vf[k, 0] <= t_min and t_min < vf[k, 1]:
                v = min(v, vf[k, 2])
        cf = p.current_faults
        c = np.inf
        for k in range(cf.shape[0]):
            if cf[k, 0] <= t_min and t_min < cf[k, 1]:
                c = min(c, cf[k, 2])
        v_bus = p.v_bus_nominal if v == np.inf else v
        i_max = p.i_max_nominal if c == np.inf else c
        return (v_bus, i_max)


BLOCKS = (Disturbance, SetpointSchedule, FaultSchedule)
