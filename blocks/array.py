"""Wheel arrays of any geometry: the spin-axis matrix, the projection to body axes, routing.

An array of N wheels is described by its spin axes, a 3xN matrix G whose column i is wheel
i's unit spin axis in body axes. The body sees h_w = G·(J·Ω) and τ_w = G·τ_i (the wheels'
reaction torques about their own axes). docs/recovery.md has the geometries of the diagrams
in diagrams/arrays/ (3 orthogonal, the 4-wheel pyramid, 3 orthogonal + 1 skewed).
"""

from __future__ import annotations

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, ColsOf, In, Out, Param, Rate

ORTHOGONAL = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
"""The thesis's array: one wheel per body axis (x, y, z), G = I."""


class AxesParam(Param):
    """A 3xN matrix parameter of unit spin axes (columns), N >= 1."""

    def check(self, value):
        problem = super().check(value)
        if problem:
            return problem
        g = np.asarray(value, float)
        if g.ndim != 2 or g.shape[0] != 3:
            return f"must be a 3xN matrix (one column per wheel), got shape {g.shape}"
        with np.errstate(over="ignore", invalid="ignore"):  # 1e300: an inf norm, told below
            norms = np.sqrt((g * g).sum(axis=0))
        if np.any(~(np.abs(norms - 1.0) <= 1e-9)):
            bad = int(np.argmax(np.abs(norms - 1.0)))
            return f"column {bad + 1} is not a unit vector: norm {norms[bad]:.6g}"
        return None


def axes_param(doc: str = "spin axes, one unit column per wheel") -> AxesParam:
    """The ``axes`` parameter every array block declares (default: the orthogonal array)."""
    return AxesParam("axes", ORTHOGONAL, unit="1", kind="array", doc=doc)


def per_wheel_problem(values, name: str) -> str | None:
    """A complaint when parameter ``name`` does not hold one value per column of ``axes``."""
    n = np.shape(values["axes"])[-1]
    if np.shape(values[name]) != (n,):
        return f"{name} must have one value per wheel ({n}), got shape {np.shape(values[name])}"
    return None


@ops.kernel_function
def project(g, v):
    """G·v for a 3xN matrix G and an (N,) vector v: the (3,) body-axis vector, each row
    summed in wheel order from 0 (so the identity gives v bit for bit)."""
    out = np.zeros(3)
    for j in range(3):
        acc = 0.0
        for i in range(g.shape[1]):
            acc = acc + g[j, i] * v[i]
        out[j] = acc
    return out


class ArrayProjection(Block):
    """Wheel quantities to body axes.  y = G·u  (G: the 3xN spin-axis matrix)

    With u the wheels' reaction torques about their spin axes it gives the body torque τ_w;
    with u their momenta J·Ω it gives h_w (Body3Axis ``torque`` and ``wheel_momentum``).
    For G = I (the orthogonal array) y = u bit for bit: each row is summed in wheel order
    starting from 0, and 1·a + 0·b = a exactly for finite b.

    Example
    -------
    ``to_body: {type: ArrayProjection, params: {axes: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}``
    """

    inputs = (In("u", shape=ColsOf("axes"), doc="one value per wheel"),)
    outputs = (Out("y", shape=(3,), unit="like:u", depends_on=("u",), doc="body axes"),)
    params = (axes_param(),)
    rate = Rate.inherited()
    vectorized = False  # a matrix product, one scenario per call

    @staticmethod
    def output(t, x, u, p):
        return (project(p.axes, u.u),)


class Mux4(Block):
    """Stack four scalars into a vector (one per wheel of a 4-wheel array).  y = [a, b, c, d]

    Example
    -------
    ``wheel_speed: {type: Mux4, params: {}}``
    """

    inputs = (In("a", shape=()), In("b", shape=()), In("c", shape=()), In("d", shape=()))
    outputs = (Out("y", shape=(4,), unit="like:a", depends_on=("a", "b", "c", "d")),)
    params = ()
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        return (np.array([u.a, u.b, u.c, u.d]),)


class Demux4(Block):
    """Split a 4-vector into scalars (one per wheel).  a = u[0], b = u[1], c = u[2], d = u[3]

    Example
    -------
    ``commands: {type: Demux4, params: {}}``
    """

    inputs = (In("u", shape=(4,)),)
    outputs = tuple(Out(n, shape=(), unit="like:u", depends_on=("u",)) for n in "abcd")
    params = ()
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        return (u.u[0], u.u[1], u.u[2], u.u[3])


BLOCKS = (ArrayProjection, Mux4, Demux4)
"""The array blocks, for the registry."""
