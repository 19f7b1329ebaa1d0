"""Forward Euler: x(t + dt) = x(t) + dt·f(t, x). First order."""

from acsflow.runtime.integrators.tableau import Tableau

TABLEAU = Tableau("euler", order=1, c=(0.0,), a=((),), b=(1.0,))
ORDER = TABLEAU.order
step = TABLEAU.step
