"""Fixed-step integrators as Butcher tableaux (tableau.py), one module per method.

Each method is a :class:`~acsflow.runtime.integrators.tableau.Tableau` whose
``step(f, t, xs, dt)`` advances a list of state arrays (one per continuous block), ``f(t,
xs)`` returning their derivatives; the code generator reads the same tableau.
"""

from acsflow.runtime.integrators import euler, rk4

INTEGRATORS = {m.TABLEAU.name: m.TABLEAU for m in (euler, rk4)}
"""Tableaux by the name a diagram's ``simulation.integrator`` uses."""
