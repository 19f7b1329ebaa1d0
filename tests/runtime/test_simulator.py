"""One Simulator (runtime/simulator.py): a run in this process, the same scenarios on an
executor, and the registry's hooks around ``acsflow run``."""

from __future__ import annotations

import os

import numpy as np
import pytest

from acsflow import cli
from acsflow.runtime.executors import BatchedExecutor
from acsflow.runtime.results import Results
from acsflow.runtime.scheduler import RunOptions
from acsflow.runtime.simulator import RunHooks, Simulator, Source

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
AXIS = os.path.join(ROOT, "diagrams", "axis.yaml")
SCENARIOS = ({"seed": 1, "setpoint_deg": 5.0}, {"seed": 2, "setpoint_deg": 6.0},
             {"seed": 3, "setpoint_deg": 4.0})


def test_a_batch_in_chunks_equals_one_run_bit_for_bit():
    sim = Simulator(Source(AXIS, scenarios=SCENARIOS, duration=20.0), "interpreted",
                    RunOptions())
    one = sim.run()
    assert sim.plan.batch == 3 and one.signals["body.angle"].shape[1] == 3
    with BatchedExecutor() as executor:
        cut = sim.batch(executor, chunk=2)
    assert len(cut.meta["executor"]["chunks"]) == 2
    assert set(cut.signals) == set(one.signals)
    for k in one.signals:
        np.testing.assert_array_equal(cut.signals[k], one.signals[k])
    # the scenarios differ (the setpoints are 5, 6 and 4 deg)
    end = one.signals["setpoint.angle"][-1, :, ...].ravel()
    np.testing.assert_allclose(end, np.radians([5.0, 6.0, 4.0]), rtol=1e-12)


def test_an_executor_needs_a_registry_by_name():
    from acsflow.blocks.registry import REGISTRY

    sim = Simulator(Source(AXIS, REGISTRY, duration=1.0), "interpreted")
    with pytest.raises(ValueError, match="registry named 'module:attribute'"):
        sim.batch(BatchedExecutor())


def test_the_manifest_names_the_run():
    sim = Simulator(Source(AXIS, scenarios=SCENARIOS[:1], duration=1.0), "interpreted",
                    RunOptions(on_nonfinite="mark"))
    m = sim.manifest(sets=["setpoint_deg=5.0"], duration=1.0)
    assert m["run"]["backend"] == "interpreted" and m["run"]["on_nonfinite"] == "mark"
    assert m["diagram"]["path"] == AXIS and m["seeds"] == [1]
    assert m["overrides"]["set"] == ["setpoint_deg=5.0"]


def test_acsflow_run_takes_its_hooks_from_the_registry(tmp_path, monkeypatch, capsys):
    """The core command knows no FDI names: a check and an after-run hook given by the
    registry (acsflow/registry.py HOOKS) are what it applies."""
    import acsflow.registry

    seen = []
    monkeypatch.setattr(acsflow.registry, "HOOKS", RunHooks(
        check=lambda diagram: seen.append(diagram.name) or [],
        after=lambda results: results.meta.__setitem__("hooked", len(results.time))))
    out = str(tmp_path / "r.npz")
    code = cli.main(["run", AXIS, "--duration", "20", "--backend", "interpreted", "--quiet",
                     "--out", out])
    assert code == 0 and seen == ["axis"]
    r = Results.load(out)
    assert r.meta["hooked"] == len(r.time) > 1
    from acsflow.runtime.errors import Where

    monkeypatch.setattr(acsflow.registry, "HOOKS", RunHooks(
        check=lambda diagram: [(Where(diagram.file, 3, "blocks"), "refused by the registry")]))
    capsys.readouterr()
    code = cli.main(["run", AXIS, "--duration", "1", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "refused by the registry" in err[0]
