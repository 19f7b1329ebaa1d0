"""Fixed-step integrators, one module each. Each exposes ``step(f, t, xs, dt)``.

``xs`` is a list of state arrays (one per continuous block) and ``f(t, xs)`` returns the
list of their derivatives; the integrator returns the states one step later.
"""

from acsflow.runtime.integrators import euler, rk4

INTEGRATORS = {"euler": euler, "rk4": rk4}
"""Integrator modules by the name a diagram's ``simulation.integrator`` uses."""
