"""Scratch blocks of the compiled-backend tests, in the one-scenario kernel convention
(independent of blocks/*.py). In a module of their own: a compiled structure's cache key
hashes the source of its blocks' modules, so the tests' own edits recompile nothing."""

from __future__ import annotations

from acsflow.blocks._core import Block, In, Out, Param, Rate


class TAbs(Block):
    """Not elementwise (Python control flow): called per scenario by both backends."""

    inputs = (In("u"),)
    outputs = (Out("y"),)
    params = (Param("scale", 1.0),)
    vectorized = False

    @staticmethod
    def output(t, x, u, p):
        if u.u > 0.0:
            return (u.u * p.scale,)
        return (-u.u * p.scale,)


class Blow(Block):
    """Test block: y = u·k, with k per scenario (drives an integrator to overflow)."""

    inputs = (In("u", ()),)
    outputs = (Out("y", (), depends_on=("u",)),)
    params = (Param("k", 1.0),)
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        return (u.u * p.k,)


class NotNumba(Block):
    """Test block whose kernel numba cannot type (a Python dict)."""

    inputs = (In("u", ()),)
    outputs = (Out("y", (), depends_on=("u",)),)
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        table = {"a": object()}
        return (u.u * len(table),)


class TTerms(Block):
    """``n`` terms of k*u/(i+1) times w[0]: ``n`` and ``w`` are static (fix the structure)."""

    inputs = (In("u"),)
    outputs = (Out("y"),)
    params = (Param("n", 3, kind="int", static=True),
              Param("w", [2.0, 0.5], kind="array", static=True), Param("k", 1.0))
    vectorized = False

    @staticmethod
    def output(t, x, u, p):
        s = 0.0
        for i in range(int(p.n)):
            s += u.u * p.k / (i + 1)
        return (s * p.w[0],)
