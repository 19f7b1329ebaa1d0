"""Every integrator of ``INTEGRATORS`` (runtime/integrators), and a tableau the code
generator cannot chain (Kutta's third-order method, registered here for the test):

- its order of accuracy, measured on the forced oscillator x'' = -x + t (closed form
  x = t + cos t - sin t; the forcing reads the time at every stage): the error ratio on
  halving dt is 2**order;
- a chained tableau: the generated loop's step (runtime/codegen.py, run by Python: the
  same source numba compiles, tests/runtime/test_compiled.py checks numba on it) equals the
  interpreter's ``Tableau.step`` bit for bit;
- a tableau the generator cannot chain: the run is interpreted and the command line says
  so in one line naming the integrator.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from acsflow.blocks.registry import REGISTRY
from acsflow.cli import main
from acsflow.runtime.codegen import tableau_of
from acsflow.runtime.compiled import simulate_compiled
from acsflow.runtime.graph import resolve
from acsflow.runtime.integrators import INTEGRATORS
from acsflow.runtime.integrators.tableau import Tableau
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.results import Results
from acsflow.runtime.scheduler import simulate

FORCED = os.path.join(os.path.dirname(os.path.abspath(__file__)), "diagrams",
                      "forced_oscillator.yaml")
KUTTA3 = Tableau("kutta3", order=3, c=(0.0, 0.5, 1.0), a=((), (0.5,), (-1.0, 2.0)),
                 b=(1.0, 4.0, 1.0), den=6.0)
"""Kutta's third-order method: stage 3 reads stages 1 and 2 (not chained)."""
TABLEAUX = {**INTEGRATORS, KUTTA3.name: KUTTA3}


@pytest.fixture(params=sorted(TABLEAUX))
def integrator(request, monkeypatch) -> str:
    """The name of each tableau, registered in INTEGRATORS for the test."""
    monkeypatch.setitem(INTEGRATORS, request.param, TABLEAUX[request.param])
    return request.param


def plan_of(integrator: str, dt: float):
    return resolve(load_diagram(FORCED, REGISTRY, [{"simulation.integrator": integrator,
                                                    "simulation.dt": dt}]))


def error(result) -> float:
    """Largest |x - (t + cos t - sin t)| over the run."""
    t = result.time
    assert t[-1] == pytest.approx(2.0)
    return float(np.max(np.abs(result["pos.y"][:, 0] - (t + np.cos(t) - np.sin(t)))))


def test_kutta3_is_no_chained_tableau_and_the_library_ones_are():
    assert not KUTTA3.chained() and tableau_of("kutta3") is None
    assert all(tab.chained() for tab in INTEGRATORS.values())


def test_order_of_accuracy(integrator):
    order = INTEGRATORS[integrator].order
    coarse, fine = (error(simulate(plan_of(integrator, dt))) for dt in (0.04, 0.02))
    assert fine < coarse < 0.1
    assert 2 ** order * 0.9 <= coarse / fine <= 2 ** order * 1.1, (integrator, coarse / fine)


def test_generated_step_or_a_one_line_refusal(integrator, tmp_path, capsys):
    plan = plan_of(integrator, 0.04)
    interpreted = simulate(plan)
    if tableau_of(integrator) is not None:
        generated = simulate_compiled(plan, tier="python")
        assert generated.meta["engine"] == "python"
        for key in ("pos.y", "vel.y"):
            np.testing.assert_array_equal(generated[key], interpreted[key], err_msg=key)
        return
    out = tmp_path / "r.npz"
    assert main(["run", FORCED, "--backend", "compiled", "--quiet", "--out", str(out),
                 "--set", f"simulation.integrator={integrator}", "--set",
                 "simulation.dt=0.04"]) == 0
    lines = capsys.readouterr().err.splitlines()
    refusal = [ln for ln in lines if f"integrator {integrator!r}" in ln]
    assert refusal == [f"acsflow: using the interpreted backend; not compilable: integrator "
                       f"{integrator!r} (its stage 3 reads stages 1, 2; the code generator "
                       f"chains each stage on the one before only)"], lines
    ran = Results.load(str(out))
    assert ran.meta["backend"] == "interpreted"
    np.testing.assert_array_equal(ran["pos.y"], interpreted["pos.y"])
