"""Continuous-time blocks: Integrator, FirstOrderLag, StateSpace, TransferFunction."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from acsflow.blocks._core import Block, ColsOf, In, Out, Param, Rate, RowsOf, ShapeOf, StateVar


class Integrator(Block):
    """Integrate the input.  ẋ = u,  y = x

    Example
    -------
    ``angle: {type: Integrator, params: {x0: 0.0}}``
    """

    inputs = (In("u", shape=ShapeOf("x0")),)
    outputs = (Out("y", shape=ShapeOf("x0"), unit="of:u*s", depends_on=()),)
    params = (Param("x0", 0.0, unit="of:u*s", kind="array", doc="initial state, in y's unit"),)
    states = (StateVar("x", initial="x0", shape=ShapeOf("x0")),)
    rate = Rate.continuous()

    @staticmethod
    def derivative(t, x, u, p):
        return u.u

    @staticmethod
    def output(t, x, u, p):
        return (x,)


class FirstOrderLag(Block):
    """y follows u with time constant tau_s.  ẋ = (u − x)/tau_s,  y = x

    Example
    -------
    ``sensor_lag: {type: FirstOrderLag, params: {tau_s: 0.05, x0: 0.0}}``
    """

    inputs = (In("u", shape=ShapeOf("x0")),)
    outputs = (Out("y", shape=ShapeOf("x0"), unit="like:u", depends_on=()),)
    params = (
        Param("tau_s", 1.0, unit="s", low=0.0, low_open=True, doc="time constant"),
        Param("x0", 0.0, unit="like:u", kind="array", doc="initial state, in u's unit"),
    )
    states = (StateVar("x", initial="x0", shape=ShapeOf("x0")),)
    rate = Rate.continuous()

    @staticmethod
    def derivative(t, x, u, p):
        return (u.u - x) / p.tau_s

    @staticmethod
    def output(t, x, u, p):
        return (x,)


def _ss_problem(values) -> str | None:
    """A complaint about the shapes of unbatched StateSpace matrices, or None."""
    a, b, c, d, x0 = (np.asarray(values[k]) for k in ("A", "B", "C", "D", "x0"))
    if a.ndim == 0:
        n = 1
    elif a.ndim == 2 and a.shape[0] == a.shape[1]:
        n = a.shape[0]
    else:
        return f"A must be a square (n, n) matrix, got shape {a.shape}"
    if b.ndim == 2 and b.shape[0] == n:
        m = b.shape[1]
    elif b.ndim < 2 and b.size == n:
        m = 1
    else:
        return f"B must be ({n}, m) (or a flat list of {n} for one scalar input), got {b.shape}"
    if c.ndim == 2 and c.shape[1] == n:
        q = c.shape[0]
    elif c.ndim < 2 and c.size == n:
        q = 1
    else:
        return f"C must be (p, {n}) (or a flat list of {n} for one scalar output), got {c.shape}"
    if d.shape != (q, m) and not (d.ndim < 2 and d.size == q * m and 1 in (q, m)):
        return f"D must be ({q}, {m}) to match B and C, got {d.shape}"
    if x0.size not in (1, n):
        return f"x0 must be a number or a list of {n}, got shape {x0.shape}"
    return None


def _ss_matrices(x, p):
    """One scenario's A (n, n), B (n, m), C (q, n), D (q, m), whatever form they were given in."""
    n = x.shape[0]
    b = np.reshape(p.B, (n, -1))
    c = np.reshape(p.C, (-1, n))
    return np.reshape(p.A, (n, n)), b, c, np.reshape(p.D, (c.shape[0], b.shape[1]))


class StateSpace(Block):
    """A linear time-invariant system.  ẋ = A·x + B·u,  y = C·x + D·u

    B may be a flat list of n (one scalar input u) and C a flat list of n (one scalar
    output y). y depends on u when any element of D is non-zero, otherwise on the state
    only (``feedthrough_for``), so a loop closed through a D = 0 system is not algebraic.

    Example
    -------
    ``plant: {type: StateSpace, params: {A: [[0, 1], [-4, -0.4]], B: [0, 1], C: [1, 0], D: 0}}``
    """

    inputs = (In("u", shape=ColsOf("B")),)
    outputs = (Out("y", shape=RowsOf("C"), depends_on=("u",)),)
    params = (
        Param("A", unit="1/s", kind="array", doc="state matrix (n, n)"),
        Param("B", unit="1", kind="array", doc="input matrix (n, m)"),
        Param("C", unit="1", kind="array", doc="output matrix (p, n)"),
        Param("D", unit="1", kind="array", doc="feedthrough matrix (p, m)"),
        Param("x0", 0.0, unit="1", kind="array", doc="initial state (n,)"),
    )
    states = (StateVar("x", initial="x0", size=lambda p: np.shape(p.A)[0] if np.ndim(p.A) else 1,
                       doc="n, from A (n, n)"),)
    rate = Rate.continuous()
    compiled = False  # shape-dependent branches on the parameters' forms
    vectorized = False  # matrix products: one scenario per call

    @classmethod
    def check_values(cls, values):
        return _ss_problem(values)

    @classmethod
    def feedthrough_for(cls, values):
        return {"y": ("u",) if np.any(np.asarray(values["D"]) != 0) else ()}

    @staticmethod
    def derivative(t, x, u, p):
        a, b, _, _ = _ss_matrices(x, p)
        return a @ x + b @ np.reshape(u.u, b.shape[1])

    @staticmethod
    def output(t, x, u, p):
        _, b, c, d = _ss_matrices(x, p)
        y = c @ x + d @ np.reshape(u.u, b.shape[1])
        return (y if np.ndim(p.C) == 2 else y[0],)


def _tf_problem(num, den) -> str | None:
    """A complaint about unbatched transfer-function coefficients, or None."""
    num, den = np.atleast_1d(num), np.atleast_1d(den)
    if num.ndim != 1 or den.ndim != 1:
        return "num and den must be flat lists of coefficients, highest power of s first"
    if den[0] == 0:
        return f"den[0] (the highest power of s) must be non-zero, got den={den.tolist()}"
    nz = np.flatnonzero(num)
    deg_num = num.size - 1 - nz[0] if nz.size else 0
    if deg_num > den.size - 1:
        return (
            f"the transfer function is improper (numerator degree {deg_num} > denominator "
            f"degree {den.size - 1}); only proper transfer functions have a state-space "
            "realisation"
        )
    return None


@lru_cache(maxsize=256)
def _realise(num: tuple[float, ...], den: tuple[float, ...]):
    """(A, B, C, D) of ``num/den`` by ``control.tf2ss`` (scipy's controller canonical form).

    ``method="scipy"`` keeps the order len(den) - 1 whether or not slycot is installed
    (slycot's route also cancels common roots, which would change the state size).
    Memoised: a pure function of the coefficients, computed once per distinct scenario.
    """
    import control  # lazily: python-control takes about a second to import

    sys = control.tf2ss(control.tf(list(num), list(den)), method="scipy")
    mats = tuple(np.array(m, dtype=np.float64) for m in (sys.A, sys.B, sys.C, sys.D))
    for m in mats:
        m.setflags(write=False)
    return mats


def _tf_matrices(p):
    """One scenario's realisation (A, B, C, D)."""
    return _realise(tuple(np.atleast_1d(p.num).tolist()), tuple(np.atleast_1d(p.den).tolist()))


class TransferFunction(Block):
    """A proper SISO transfer function.  Y(s)/U(s) = num(s)/den(s)

    y depends on u when the transfer function is biproper (deg num = deg den), otherwise
    (strictly proper) on the state only.

    Example
    -------
    ``motor: {type: TransferFunction, params: {num: [2.0], den: [0.5, 1.0]}}``
    """

    inputs = (In("u", shape=()),)
    outputs = (Out("y", shape=(), depends_on=("u",)),)
    params = (
        Param("num", unit="1", kind="array", doc="numerator, highest power first"),
        Param("den", unit="1", kind="array", doc="denominator, highest power first"),
    )
    states = (StateVar("x", size=lambda p: np.size(p.den) - 1,
                       doc='len(den) - 1: the realisation control.tf2ss(tf(num, den), '
                           'method="scipy"), controller canonical form'),)
    rate = Rate.continuous()
    compiled = False  # calls python-control to build the realisation
    vectorized = False  # a realisation (matrix products) per scenario

    @classmethod
    def check_values(cls, values):
        return _tf_problem(values["num"], values["den"])

    @classmethod
    def feedthrough_for(cls, values):
        _, _, _, d = _realise(
            tuple(np.atleast_1d(values["num"])), tuple(np.atleast_1d(values["den"]))
        )
        return {"y": ("u",) if np.any(d != 0) else ()}

    @staticmethod
    def derivative(t, x, u, p):
        a, b, _, _ = _tf_matrices(p)
        return a @ x + b[:, 0] * u.u

    @staticmethod
    def output(t, x, u, p):
        _, _, c, d = _tf_matrices(p)
        return (c[0] @ x + d[0, 0] * u.u,)


BLOCKS = (Integrator, FirstOrderLag, StateSpace, TransferFunction)
"""The continuous blocks, for the registry."""
