"""Torque allocation on a wheel array: weighted minimum-norm pseudo-inverse, null-space steering.

The attitude PIDs ask for a body-axis demand u (3,) in volts, as they do for one wheel per
axis; the allocation turns it into N wheel commands. **[R]** The mapping, chosen so that
the thesis's 3 orthogonal wheels come out bit for bit as today's diagrams/acs.yaml:

    PID j reads the axis trim (G·t)_j, with t the wheels' friction trims (N,), and outputs
        u_j = (G·t)_j + K_d·(...)_j              (blocks/control.py PID, unchanged)
    wheel command  v = A·u + (I − A·G)·t + n      (= t + A·(u − G·t) + n)
    A = W·Gᵀ·(G·W·Gᵀ)⁺,  W = diag(w)

so each wheel sits at its own trim plus its share of the PIDs' deviation from trim,
u − G·t, and G·(v − t) = u − G·t: the command torque the three PIDs ask for, k_t·G_d·(u −
G·t) in N·m, is what the array gives (the wheels' reaction torque is −k_t·G_d·(v − t) about
each axis while the current follows the command). For G = I and w = 1, A = I and I − A·G = 0
exactly, so v = u bit for bit. A is the minimiser of Σ v_i'²/w_i subject to G·v' = u − G·t;
a wheel of weight 0 gets no share (it is held at its trim: no deliberate torque) and a
derated wheel (0 < w < 1) a smaller one. ``n`` is the null-space command
(NullSpaceSteering), already torque-free. Nothing here handles saturation: each wheel clips
its own command to ±5 V (MotorTorqueControl), as on the orthogonal array.
"""

from __future__ import annotations

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, ColsOf, In, Out, Param, Rate
from acsflow.blocks.array import axes_param, per_wheel_problem

RANK_TOL = 1e-6
"""**[R]** G·W·Gᵀ is taken as full rank when det > RANK_TOL·(trace/3)³ (1 for a healthy
pyramid at its 35.26° elevation, 0 for 3 orthogonal wheels with one out)."""


@ops.kernel_function
def _inverse3(m):
    """The inverse of a 3x3 matrix by its adjugate (the identity gives the identity exactly)
    and its determinant."""
    c00 = m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]
    c01 = m[1, 2] * m[2, 0] - m[1, 0] * m[2, 2]
    c02 = m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]
    c10 = m[0, 2] * m[2, 1] - m[0, 1] * m[2, 2]
    c11 = m[0, 0] * m[2, 2] - m[0, 2] * m[2, 0]
    c12 = m[0, 1] * m[2, 0] - m[0, 0] * m[2, 1]
    c20 = m[0, 1] * m[1, 2] - m[0, 2] * m[1, 1]
    c21 = m[0, 2] * m[1, 0] - m[0, 0] * m[1, 2]
    c22 = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    det = m[0, 0] * c00 + m[0, 1] * c01 + m[0, 2] * c02
    out = np.zeros((3, 3))
    if det != 0.0:
        out[0, 0] = c00 / det
        out[0, 1] = c10 / det
        out[0, 2] = c20 / det
        out[1, 0] = c01 / det
        out[1, 1] = c11 / det
        out[1, 2] = c21 / det
        out[2, 0] = c02 / det
        out[2, 1] = c12 / det
        out[2, 2] = c22 / det
    return out, det


@ops.kernel_function
def weighted_gram(g, w):
    """M = G·W·Gᵀ (3x3) for spin axes G (3, N) and weights w (N,) (negative ones as 0)."""
    m = np.zeros((3, 3))
    for k in range(3):
        for j in range(3):
            acc = 0.0
            for i in range(g.shape[1]):
                acc = acc + max(w[i], 0.0) * g[k, i] * g[j, i]
            m[k, j] = acc
    return m


@ops.kernel_function
def lost_direction(m):
    """The unit body direction that M = G·W·Gᵀ cannot torque (rank 2: the cross product of
    its two most independent rows); zeros when M has full rank or rank <= 1."""
    d = np.zeros(3)
    s = (m[0, 0] + m[1, 1] + m[2, 2]) / 3.0
    if s <= 0.0 or _inverse3(m)[1] > RANK_TOL * s * s * s:
        return d
    best = 0.0
    for a in range(3):
        b = (a + 1) % 3
        cx = m[a, 1] * m[b, 2] - m[a, 2] * m[b, 1]
        cy = m[a, 2] * m[b, 0] - m[a, 0] * m[b, 2]
        cz = m[a, 0] * m[b, 1] - m[a, 1] * m[b, 0]
        size = np.sqrt(cx * cx + cy * cy + cz * cz)
        if size > best:
            best = size
            d[0] = cx / size
            d[1] = cy / size
            d[2] = cz / size
    if best <= np.sqrt(RANK_TOL) * s * s:  # rank <= 1: no single lost direction
        d[:] = 0.0
    return d


@ops.kernel_function
def gram_pinv(m):
    """The Moore-Penrose pseudo-inverse of a symmetric positive semi-definite 3x3 M: the
    inverse at full rank; at rank 2 (M + s·d·dᵀ)⁻¹ − d·dᵀ/s with d the lost direction and
    s = trace/3; at rank 1 M/trace²."""
    s = (m[0, 0] + m[1, 1] + m[2, 2]) / 3.0
    if s <= 0.0:
        return np.zeros((3, 3))
    inv, det = _inverse3(m)
    if det > RANK_TOL * s * s * s:
        return inv
    d = lost_direction(m)
    if d[0] == 0.0 and d[1] == 0.0 and d[2] == 0.0:
        return m / (9.0 * s * s)
    lifted = m.copy()
    for k in range(3):
        for j in range(3):
            lifted[k, j] = lifted[k, j] + s * d[k] * d[j]
    out = _inverse3(lifted)[0]
    for k in range(3):
        for j in range(3):
            out[k, j] = out[k, j] - d[k] * d[j] / s
    return out


@ops.kernel_function
def allocation_matrix(g, w):
    """A = W·Gᵀ·(G·W·Gᵀ)⁺ (N, 3): the weighted minimum-norm map from a body-axis demand to
    the wheels (exactly the identity for G = I, w = 1)."""
    minv = gram_pinv(weighted_gram(g, w))
    n = g.shape[1]
    a = np.zeros((n, 3))
    for i in range(n):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc = acc + g[k, i] * minv[k, j]
            a[i, j] = max(w[i], 0.0) * acc
    return a


@ops.kernel_function
def null_projector(g, a):
    """P = I − A·G (N, N): P·x is torque-free (G·P = 0 on the range the weights span)."""
    n = g.shape[1]
    out = np.zeros((n, n))
    for i in range(n):
        for k in range(n):
            acc = 0.0
            for j in range(3):
                acc = acc + a[i, j] * g[j, k]
            out[i, k] = (1.0 if i == k else 0.0) - acc
    return out


class TorqueAllocation(Block):
    """Body-axis demand to wheel commands.  v = A·u + (I − A·G)·t + n,  A = W·Gᵀ·(G·W·Gᵀ)⁺

    The weighted minimum-norm pseudo-inverse allocation (module docstring: the PIDs' voltage
    demand u includes the axis trim G·t, which ``axis_trim`` gives them; t are the wheels'
    friction trims). G·(v − n − t) = u − G·t while G·W·Gᵀ has full rank; a wheel of weight 0
    is out (held at its trim), a derated one takes a smaller share. With fewer than three
    independent wheels left (3 orthogonal wheels, one out) A uses the pseudo-inverse: the
    demand along the lost direction is dropped. For G = I and w = 1 v = u bit for bit.

    Example
    -------
    ``allocation: {type: TorqueAllocation, params: {axes: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}``
    """

    inputs = (
        In("demand", (3,), "V", doc="PID commands per body axis"),
        In("trim", ColsOf("axes"), "V", doc="wheel friction trims"),
        In("weight", ColsOf("axes"), "1", doc="allocation weights"),
        In("null", ColsOf("axes"), "V", doc="null-space command"),
    )
    outputs = (
        Out("command", ColsOf("axes"), "V", depends_on=("demand", "trim", "weight", "null"),
            doc="wheel command voltages"),
        Out("axis_trim", (3,), "V", depends_on=("trim",), doc="G*t, the PIDs' trims"),
    )
    params = (axes_param(),)
    rate = Rate.inherited()
    vectorized = False  # matrix algebra, one scenario per call

    @staticmethod
    def output(t, x, u, p):
        g = p.axes
        a = allocation_matrix(g, u.weight)
        proj = null_projector(g, a)
        n = g.shape[1]
        v = np.zeros(n)
        for i in range(n):
            acc = 0.0
            for j in range(3):
                acc = acc + a[i, j] * u.demand[j]
            for k in range(n):
                acc = acc + proj[i, k] * u.trim[k]
            v[i] = acc + u.null[i]
        axis_trim = np.zeros(3)
        for j in range(3):
            acc = 0.0
            for i in range(n):
                acc = acc + g[j, i] * u.trim[i]
            axis_trim[j] = acc
        return (v, axis_trim)


class NullSpaceSteering(Block):
    """Null-space momentum management.  n = P·(m ⊙ clip(−k·(Ω − Ω_ref), ±v_max)),  P = I − A·G

    Drives the wheel speeds Ω along the array's null space towards the bias Ω_ref without
    any body torque: G·n = 0 (to rounding) whatever Ω, so the body sees nothing while the
    wheels trade momentum among themselves; the range-space part of Ω − Ω_ref is the
    momentum dump's (ArrayMomentumDump, same Ω_ref). m_i = 1 for a wheel in use (w_i > 0),
    0 for one that is out, so an out wheel is never steered and the others do not
    compensate it; with three independent wheels or fewer there is no null space and n = 0.
    The speed of a wheel whose trim holds it at Ω_ref settles there: **[R]** Ω_ref is the
    wheels' initial speeds in the diagrams (25 rad/s, away from zero, where the friction
    sign flips and the EMF limit jumps, and from the 66.5 rad/s top speed), so the trims
    stay valid.

    **[R]** k = 0.014 V/(rad/s): the null-space speed error decays with time constant
    J/(k·k_t·G_d) = 0.0077/(0.014·0.00551) = 100 s, 2x faster than the dump's 200 s and 20x
    slower than the attitude loop. **[R]** v_max = 0.5 V per wheel (a tenth of the ±5 V
    command range: the steering never takes the attitude loop's headroom).

    Example
    -------
    ``nullspace: {type: NullSpaceSteering, params: {speed_ref: [25, 25, 25], gain: 0.014}}``
    """

    inputs = (
        In("speed", ColsOf("axes"), "rad/s", doc="wheel speeds"),
        In("weight", ColsOf("axes"), "1", doc="allocation weights"),
    )
    outputs = (Out("command", ColsOf("axes"), "V", depends_on=("speed", "weight"),
                   doc="null-space command"),)
    params = (
        axes_param(),
        Param("speed_ref", [25.0, 25.0, 25.0], unit="rad/s", kind="array",
              doc="speed bias per wheel"),
        Param("gain", 0.014, unit="V*s/rad", low=0.0, doc="steering gain k [R]"),
        Param("command_max", 0.5, unit="V", low=0.0, doc="bound per wheel [R]"),
    )
    rate = Rate.inherited()
    vectorized = False  # matrix algebra, one scenario per call

    @classmethod
    def check_values(cls, values):
        return per_wheel_problem(values, "speed_ref")

    @staticmethod
    def output(t, x, u, p):
        g = p.axes
        n = g.shape[1]
        proj = null_projector(g, allocation_matrix(g, u.weight))
        want = np.zeros(n)
        for i in range(n):
            if u.weight[i] > 0.0:
                want[i] = ops.clip(-p.gain * (u.speed[i] - p.speed_ref[i]),
                                   -p.command_max, p.command_max)
        out = np.zeros(n)
        for i in range(n):
            acc = 0.0
            for k in range(n):
                acc = acc + proj[i, k] * want[k]
            out[i] = acc
        return (out,)


BLOCKS = (TorqueAllocation, NullSpaceSteering)
"""The allocation blocks, for the registry."""
