"""The composed build compiles in several processes (runtime/compose_build.py ``_Helpers``):
a helper process compiles a share of the structure functions into numba's cache while this
one compiles the glue and the rest, then loads the helper's; the run is the interpreter's
bit for bit, and a second build of the same plan compiles nothing."""

from __future__ import annotations

import os

import numpy as np
import pytest
import test_compiled as tc

from acsflow.runtime import compose_build
from acsflow.runtime.compose_build import PlanBuild, _cost
from acsflow.runtime.compose_engine import probe_args, simulate_composed
from acsflow.runtime.scheduler import simulate

pytest.importorskip("numba")
_take_part = compose_build._Helpers.take_part


def test_a_helper_process_compiles_a_share_and_the_run_agrees(tmp_path, monkeypatch):
    monkeypatch.setenv("ACSFLOW_CACHE", str(tmp_path / "cache"))  # cold
    monkeypatch.setenv("ACSFLOW_BUILD_JOBS", "2")
    monkeypatch.setattr(compose_build, "_CFUNCS", {})  # nothing compiled in this process
    diagram = tc.tiny()
    diagram.simulation(dt=0.01, duration=0.6, integrator="rk4")
    plan = tc.plan_of(diagram)
    b = PlanBuild(plan)
    functions = [(k, n) for k, s in b.structures.items() for n in s["functions"]]
    assert len(functions) >= 2
    monkeypatch.setattr(compose_build, "HELPER_START_S", 0.0)  # a helper even for this
    started = []
    popen, claim = compose_build.subprocess.Popen, compose_build.claim

    def recorded(*args, **kwargs):
        started.append(args[0])
        return popen(*args, **kwargs)

    def leave_the_first(folder, key, name):  # this process leaves the costliest to the helper
        return (key, name) != first[0] and claim(folder, key, name)

    first = []
    monkeypatch.setattr(compose_build.subprocess, "Popen", recorded)
    monkeypatch.setattr(compose_build, "claim", leave_the_first)
    def take_part(self, progress):
        first.extend(self.todo[:1])
        _take_part(self, progress)

    monkeypatch.setattr(compose_build._Helpers, "take_part", take_part)
    entry, seconds, served = b.compiled_entry(probe_args(plan))
    assert len(started) == 1 and not served  # one helper; compiled, not served by a cache
    # what the helper compiled, this process loaded from numba's cache: a hit each
    hits = {kn: compose_build._CFUNCS[kn].cache_hits for kn in functions}
    assert hits[first[0]] == 1 and sum(hits.values()) >= 1, hits
    assert all(os.path.exists(s["path"][:-3] + ".ok") for s in b.structures.values())
    result = simulate_composed(plan)
    reference = simulate(plan)
    for key in reference.signals:
        assert result[key].tobytes() == reference[key].tobytes(), key
    # built: a new build of the same plan starts no helper and compiles nothing
    monkeypatch.setattr(compose_build, "_CFUNCS", {})
    again = PlanBuild(plan)
    assert again.cached() and again.unbuilt_seconds() == 0
    again.compiled_entry(probe_args(plan))
    assert len(started) == 1
    assert all(cf.cache_hits == 1 for cf in compose_build._CFUNCS.values())
    np.testing.assert_array_equal(simulate_composed(plan)["integ.y"], reference["integ.y"])


def test_one_process_when_one_job_is_asked(tmp_path, monkeypatch):
    monkeypatch.setenv("ACSFLOW_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("ACSFLOW_BUILD_JOBS", "1")
    assert compose_build.build_jobs() == 1
    monkeypatch.setenv("ACSFLOW_BUILD_JOBS", "x")  # not a number: the usable cores
    assert compose_build.build_jobs() >= 1


def test_cost_counts_each_function_of_a_module():
    source = "X = 1\n\ndef p0(a):\n    b = a\n    return b\n\ndef der(a):\n    return a\n"
    costs = _cost(source)
    assert list(costs) == ["p0", "der"] and costs["p0"] > costs["der"] > 0


def test_a_block_made_at_run_time_compiles_here(tmp_path, monkeypatch):
    """A block class no new process can name (made in a function): no helper is started,
    this process compiles everything, and the run agrees."""
    from acsflow.blocks.math import Gain
    from acsflow.blocks.registry import REGISTRY

    class LocalGain(Gain):
        """Gain, made at run time."""

    monkeypatch.setenv("ACSFLOW_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("ACSFLOW_BUILD_JOBS", "2")
    monkeypatch.setattr(compose_build, "HELPER_START_S", 0.0)
    monkeypatch.setattr(compose_build, "_CFUNCS", {})
    started = []
    popen = compose_build.subprocess.Popen
    monkeypatch.setattr(compose_build.subprocess, "Popen",
                        lambda *a, **k: started.append(a) or popen(*a, **k))
    diagram = tc.tiny()
    diagram.simulation(dt=0.01, duration=0.6, integrator="rk4")
    text = open(diagram.save(str(tmp_path / "d.yaml")), encoding="utf-8").read()
    (tmp_path / "d.yaml").write_text(text.replace("type: Gain", "type: LocalGain"))
    plan = tc.plan_of(str(tmp_path / "d.yaml"), registry=dict(REGISTRY, LocalGain=LocalGain))
    assert plan.node("gain").block is LocalGain
    result = simulate_composed(plan)
    assert started == [] and result.meta["compile_cached"] is False
    reference = simulate(plan)
    for key in reference.signals:
        assert result[key].tobytes() == reference[key].tobytes(), key
