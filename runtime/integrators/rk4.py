"""Classical fourth-order Runge-Kutta. Fourth order; four derivative evaluations per step."""

from acsflow.runtime.integrators.tableau import Tableau

TABLEAU = Tableau("rk4", order=4, c=(0.0, 0.5, 0.5, 1.0),
                  a=((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)), b=(1.0, 2.0, 2.0, 1.0), den=6.0)
ORDER = TABLEAU.order
step = TABLEAU.step
