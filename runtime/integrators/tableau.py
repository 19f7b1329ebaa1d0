"""Explicit Runge-Kutta methods as data (Butcher tableaux), one step for both engines.

A method with stages i = 1..s takes ``k_i = f(t + c_i dt, x + sum_j (a_ij dt) k_j)`` and
``x(t + dt) = x + (dt / den) * (b_1 k_1 + ... + b_s k_s)`` (weights kept as the integers of
the textbook form, e.g. RK4's 1, 2, 2, 1 over 6). :meth:`Tableau.step` is the interpreter's
step (lists of arrays); runtime/codegen.py writes the same sums, in the same order, into
the fused loop, so both engines agree bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tableau:
    """``c`` (s,), ``a`` rows of the strictly lower triangle (row i: a_i1..a_i,i-1),
    ``b`` (s,) over ``den``; ``order`` is the method's order of accuracy."""

    name: str
    order: int
    c: tuple[float, ...]
    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    den: float = 1.0

    def chained(self) -> bool:
        """True when each stage reads the previous stage only (a_ij = 0 but for j = i - 1),
        the form the code generator writes as one loop over the stages."""
        return all(all(v == 0.0 for v in row[:-1]) for row in self.a[1:])

    def step(self, f, t, xs, dt, k1=None):
        """One step: ``f(t, xs)`` gives the derivatives of the list of states ``xs``;
        ``k1`` may pass the ones already evaluated at (t, xs)."""
        ks = [f(t, xs) if k1 is None else k1]
        for i in range(1, len(self.c)):
            stage = list(xs)
            for j, a in enumerate(self.a[i]):
                if a != 0.0:
                    stage = [s + (a * dt) * k for s, k in zip(stage, ks[j], strict=True)]
            ks.append(f(t + self.c[i] * dt, stage))
        total = None
        for w, k in zip(self.b, ks, strict=True):
            term = k if w == 1.0 else [w * e for e in k]
            total = term if total is None else [p + q for p, q in zip(total, term, strict=True)]
        return [x + (dt / self.den) * s for x, s in zip(xs, total, strict=True)]
