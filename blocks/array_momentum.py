"""Momentum dumping on a wheel array's total momentum, with a lost direction left alone."""

from __future__ import annotations

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Out, Param, Rate
from acsflow.blocks.array import axes_param, per_wheel_problem, project
from acsflow.blocks.momentum import MomentumDump, dump_law


class ArrayMomentumDump(Block):
    """Momentum dumping on an array.  τ = clip(τ_d − (d·τ_d)·d − c_l·(d·I·ω)·d, ±τ_max)

    τ_d is MomentumDump's law per body axis, −k·dz(H − H_ref, δ) − c·I·ω (the same function,
    blocks.momentum.dump_law), with the reference momentum of the whole array,
    H_ref = J·G·clip(Ω_ref, ±ref_max): the wheels' reference speeds (N,) through the spin
    axes G. Internal exchanges among the wheels (null-space motion, NullSpaceSteering) leave
    H unchanged and are not fought. For G = I and d = 0 it is MomentumDump bit for bit.

    ``lost`` is the unit body direction that the remaining wheels cannot torque
    (Reconfiguration: 3 orthogonal wheels with one out), or zeros. Along it the dump stops
    pushing: the momentum law, which would ask the body to hold a momentum that no wheel
    along d can take up, and the ordinary rate term are removed, and the body's spin about
    d is only despun at the low bandwidth c_l. **[R]** c_l = 0.01 1/s (a third of c; the
    magnetorquer bound τ_max sets the pace first: a yaw wheel that sheds 0.15 N·m·s is
    despun in ~5 min, while the healthy axes keep their full law).

    Example
    -------
    ``dump: {type: ArrayMomentumDump, params: {speed_ref: [25.0, 25.0, 25.0]}}``
    """

    inputs = (In("momentum", (3,), "N*m*s", doc="total angular momentum, body axes"),
              In("rate", (3,), "rad/s", doc="body rates"),
              In("lost", (3,), "1", doc="lost direction, unit or zeros"))
    outputs = (Out("torque", (3,), "N*m", depends_on=("momentum", "rate", "lost"),
                   doc="dumping torque"),)
    params = (
        *(MomentumDump.param(name) for name in ("enabled", "gain", "torque_max", "deadband")),
        axes_param(),
        Param("speed_ref", [25.0, 25.0, 25.0], unit="rad/s", kind="array",
              doc="wheel reference speeds"),
        *(MomentumDump.param(name) for name in ("ref_max", "wheel_inertia", "damping")),
        Param("lost_damping", 0.01, unit="1/s", low=0.0, doc="despin gain along d [R]"),
        MomentumDump.param("inertia"),
    )
    rate = Rate.inherited()
    vectorized = False  # a matrix product, one scenario per call

    @classmethod
    def check_values(cls, values):
        return per_wheel_problem(values, "speed_ref")

    @staticmethod
    def output(t, x, u, p):
        k, d, m = p.enabled * p.gain, p.deadband, p.torque_max
        c, c_lost = p.enabled * p.damping, p.enabled * p.lost_damping
        n = p.speed_ref.shape[0]
        ref = np.zeros(n)
        for i in range(n):
            ref[i] = ops.clip(p.speed_ref[i], -p.ref_max, p.ref_max)
        h_ref = project(p.axes, ref)
        raw = np.zeros(3)
        along, spin = 0.0, 0.0
        for j in range(3):
            raw[j] = dump_law(u.momentum[j] - p.wheel_inertia * h_ref[j], u.rate[j], k, d, c,
                              p.inertia[j])
            along = along + u.lost[j] * raw[j]
            spin = spin + u.lost[j] * (p.inertia[j] * u.rate[j])
        out = np.zeros(3)
        for j in range(3):
            out[j] = ops.clip(raw[j] - along * u.lost[j] - c_lost * spin * u.lost[j], -m, m)
        return (out,)


BLOCKS = (ArrayMomentumDump,)
"""The array's momentum dump, for the registry."""
