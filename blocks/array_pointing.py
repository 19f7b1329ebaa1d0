"""Pointing with a lost axis: the attitude error without its twist about the lost direction,
and pointing measured as angles between commanded and actual body-axis directions."""

from __future__ import annotations

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Out, Rate


@ops.kernel_function
def error_quaternion(e0, e1, e2):
    """The error quaternion q_e = q_c*⊗q (scalar first, q_e0 >= 0) of Body3Axis's error
    rotation vector e = −θ·n (θ = |e| <= π; Body3Axis.error)."""
    angle = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    if angle < 1e-300:
        return 1.0, 0.0, 0.0, 0.0
    s = -np.sin(0.5 * angle) / angle
    return np.cos(0.5 * angle), s * e0, s * e1, s * e2


@ops.kernel_function
def axis_angle(w, x, y, z, d0, d1, d2):
    """The angle (rad, in [0, π]) between the unit body direction d and its image R(q)·d
    under the error quaternion q = (w, x, y, z): how far the actual direction of the body
    axis d is from its commanded direction. Defined whatever the attitude (no Euler angles)."""
    # R(q)·d = d + 2w(v×d) + 2 v×(v×d)
    cx, cy, cz = y * d2 - z * d1, z * d0 - x * d2, x * d1 - y * d0
    r0 = d0 + 2.0 * (w * cx + (y * cz - z * cy))
    r1 = d1 + 2.0 * (w * cy + (z * cx - x * cz))
    r2 = d2 + 2.0 * (w * cz + (x * cy - y * cx))
    sx, sy, sz = d1 * r2 - d2 * r1, d2 * r0 - d0 * r2, d0 * r1 - d1 * r0
    return np.arctan2(np.sqrt(sx * sx + sy * sy + sz * sz), d0 * r0 + d1 * r1 + d2 * r2)


@ops.kernel_function
def swing_error(e, d):
    """The error rotation vector (3,) that turns the body axis d onto its commanded direction
    and leaves the twist about d out: q_e = T⊗S with T a rotation about d and S about an
    axis ⊥ d in body axes; returns −θ_S·n_S (Body3Axis.error's convention), whose angle is
    the pointing error of d."""
    w, x, y, z = error_quaternion(e[0], e[1], e[2])
    along = x * d[0] + y * d[1] + z * d[2]
    size = np.sqrt(w * w + along * along)
    tw, tx, ty, tz = 1.0, 0.0, 0.0, 0.0
    if size > 1e-12:  # else a 180-degree swing: no twist to take out
        tw, tx, ty, tz = w / size, along * d[0] / size, along * d[1] / size, along * d[2] / size
    # S = T*⊗q_e with T* = (tw, −t)
    s0 = tw * w + (tx * x + ty * y + tz * z)
    s1 = tw * x - w * tx - (ty * z - tz * y)
    s2 = tw * y - w * ty - (tz * x - tx * z)
    s3 = tw * z - w * tz - (tx * y - ty * x)
    if s0 < 0.0:
        s0, s1, s2, s3 = -s0, -s1, -s2, -s3
    sv = np.sqrt(s1 * s1 + s2 * s2 + s3 * s3)
    out = np.zeros(3)
    if sv > 1e-300:
        scale = -2.0 * np.arctan2(sv, s0) / sv
        out[0], out[1], out[2] = scale * s1, scale * s2, scale * s3
    return out


class PointingError(Block):
    """Attitude error that leaves out a lost axis, and pointing per body axis.

    ``error`` is Body3Axis's error rotation vector e (the shortest rotation to the command)
    while ``lost`` is zero, bit for bit; with a lost direction d (Reconfiguration: 3 wheels,
    one out) it is the swing part only, −θ_S·n_S with q_e = T⊗S, T the twist about d: the
    rotation that points the body axis d at its commanded direction, perpendicular to d, so
    the healthy axes stop chasing a rotation about d that no wheel can make and the body
    may spin about d. ``pointing`` is, for each body axis x, y, z, the angle between its
    commanded and its actual direction (atan2 of the cross and dot products of e_i and
    R(q_e)·e_i), a measure defined while the body spins about any axis, unlike Euler angles;
    ``pointing_lost`` is the same angle for d (0 while d = 0), which is |error| then.

    Example
    -------
    ``pointing: {type: PointingError, params: {}}``
    """

    inputs = (In("error_in", (3,), "rad", doc="Body3Axis.error"),
              In("lost", (3,), "1", doc="lost direction, unit or zeros"))
    outputs = (
        Out("error", (3,), "rad", depends_on=("error_in", "lost"), doc="error the PIDs read"),
        Out("pointing", (3,), "rad", depends_on=("error_in", "lost"),
            doc="angle of each body axis from its commanded direction"),
        Out("pointing_lost", (), "rad", depends_on=("error_in", "lost"),
            doc="angle of the lost direction from its command"),
    )
    params = ()
    rate = Rate.inherited()
    vectorized = False  # branches on the lost direction, one scenario per call

    @staticmethod
    def output(t, x, u, p):
        e, d = u.error_in, u.lost
        w, q1, q2, q3 = error_quaternion(e[0], e[1], e[2])
        pointing = np.zeros(3)
        pointing[0] = axis_angle(w, q1, q2, q3, 1.0, 0.0, 0.0)
        pointing[1] = axis_angle(w, q1, q2, q3, 0.0, 1.0, 0.0)
        pointing[2] = axis_angle(w, q1, q2, q3, 0.0, 0.0, 1.0)
        if d[0] == 0.0 and d[1] == 0.0 and d[2] == 0.0:
            out = np.zeros(3)
            out[0], out[1], out[2] = e[0], e[1], e[2]
            return (out, pointing, 0.0)
        return (swing_error(e, d), pointing, axis_angle(w, q1, q2, q3, d[0], d[1], d[2]))


BLOCKS = (PointingError,)
"""The pointing block, for the registry."""
