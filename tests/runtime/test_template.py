"""A resolved template (runtime/template.py): a batch evaluated on one flatten equals the
per-scenario flattens exactly, with the same errors. The diagrams are files on purpose:
a subsystem named by a parameter (a structural key) is a file the loader must read."""

from __future__ import annotations

import numpy as np
import pytest

from acsflow.blocks.registry import REGISTRY
from acsflow.runtime.errors import DiagramError
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.template import Template, same

LAG = """schema: 1
diagram: lag
parameters: {tau: 0.1, gain: 1.0}
inports: {u: [g.u]}
outports: {y: lag.y}
blocks:
  g: {type: Gain, params: {k: $gain}}
  lag: {type: FirstOrderLag, params: {tau_s: $tau}}
connections:
  - g.y -> lag.u
"""
SLOW = LAG.replace("tau: 0.1", "tau: 0.5")
TOP = """schema: 1
diagram: top
parameters: {k: 2.0, level: 3.0, sub: lag.yaml, tau: 0.2}
blocks:
  clock: {type: Clock}
  g: {type: Gain, params: {k: $k}}
  c: {type: Constant, params: {value: [$level, 1.0]}}
  f: {type: $sub, params: {tau: $tau}}
connections: [clock.y -> g.u, g.y -> f.u]
simulation: {dt: 0.01, duration: 0.2}
log: {signals: [g.y, f.y, c.y]}
"""


@pytest.fixture
def top(tmp_path, monkeypatch):
    for name, text in (("lag", LAG), ("slow", SLOW), ("top", TOP)):
        (tmp_path / f"{name}.yaml").write_text(text)
    monkeypatch.chdir(tmp_path)
    return "top.yaml"


def per_scenario(path, scenarios):
    """What every scenario's own flatten gives (the loader without a template)."""
    return [load_diagram(path, REGISTRY, [s]) for s in scenarios]


def assert_same_batch(flat, singles):
    for i, one in enumerate(singles):
        assert list(one.nodes) == list(flat.nodes)
        for path, node in one.nodes.items():
            got = flat.nodes[path].params[i]
            assert got.keys() == node.params[0].keys()
            for k, v in node.params[0].items():
                assert same(got[k], v), (i, path, k, got[k], v)
        assert flat.simulation.seeds[i] == one.simulation.seeds[0]
    assert flat.parameters == singles[0].parameters


SCENARIOS = [
    {"k": 1.5},  # a top parameter
    {"tau": 0.3, "seed": 4},  # one passed down into the subsystem
    {"f.gain": 4.0, "level": -1.0},  # a subsystem's own parameter, a list item
    {"f/lag.tau_s": 0.7, "c.value": [2.0, 3.0]},  # leaves
    {"g.k": "2 V/rad"},  # a quantity
    {},
]


def test_a_batch_on_one_flatten_equals_the_flatten_of_each_scenario(top):
    template = Template(top, REGISTRY)
    flat = template.batch(SCENARIOS)
    assert template.fallbacks == 0 and len(template.traces) == 1
    assert_same_batch(flat, per_scenario(top, SCENARIOS))
    assert [p["tau_s"] for p in flat.nodes["f/lag"].params] == [0.2, 0.3, 0.2, 0.7, 0.2, 0.2]
    np.testing.assert_array_equal(flat.nodes["c"].params[2]["value"], [-1.0, 1.0])
    assert flat.nodes["g"].param_units == {}  # scenario 0's (the quantity is scenario 4's)
    assert flat.nodes["g"].params[4]["k"] == 2.0


def test_a_structural_key_is_flattened_once_per_value(top):
    """``sub`` names the subsystem file: the scenarios with slow.yaml share one flatten."""
    scenarios = [{"sub": "slow.yaml", "f.gain": g} for g in (0.5, 1.0, 2.0)]
    template = Template(top, REGISTRY)
    flat = template.batch(scenarios)
    assert template.fallbacks == 0 and len(template.traces) == 2  # the default, slow.yaml
    assert_same_batch(flat, per_scenario(top, scenarios))
    assert [p["k"] for p in flat.nodes["f/g"].params] == [0.5, 1.0, 2.0]
    assert flat.nodes["f/lag"].params[0]["tau_s"] == 0.2  # the parent's tau, not slow's


def test_the_simulator_loads_a_batch_through_a_template(top, monkeypatch):
    import acsflow.runtime.loader as loader
    from acsflow.runtime.simulator import Source

    calls = []
    flatten = loader._flatten
    monkeypatch.setattr(loader, "_flatten", lambda *a: calls.append(1) or flatten(*a))
    scenarios = [{"k": float(k)} for k in range(100)]
    flat = Source(top, REGISTRY, scenarios).flat()
    assert len(calls) == 1  # one flatten for 100 scenarios
    assert_same_batch(flat, per_scenario(top, scenarios[:3]))


def test_a_second_load_reuses_the_kept_template_until_a_file_changes(top, tmp_path,
                                                                    monkeypatch):
    """The same file loaded again: no flatten; a subsystem file rewritten (same size, so
    only its content tells) or another registry: a new template, with the new values."""
    import acsflow.runtime.loader as loader
    from acsflow.runtime.simulator import Source

    calls = []
    flatten = loader._flatten
    monkeypatch.setattr(loader, "_flatten", lambda *a: calls.append(1) or flatten(*a))
    scenarios = [{"k": float(k)} for k in range(3)]
    first = Source(top, REGISTRY, scenarios).flat()
    again = Source(top, REGISTRY, scenarios).flat()
    assert len(calls) == 1
    assert_same_batch(again, per_scenario(top, scenarios))
    assert [p["k"] for p in first.nodes["f/g"].params] == [1.0] * 3
    calls.clear()
    (tmp_path / "lag.yaml").write_text(LAG.replace("gain: 1.0", "gain: 3.0"))
    changed = Source(top, REGISTRY, scenarios).flat()
    assert len(calls) == 1 and [p["k"] for p in changed.nodes["f/g"].params] == [3.0] * 3
    Source(top, dict(REGISTRY), scenarios).flat()
    assert len(calls) == 2


@pytest.mark.parametrize("bad, index", [
    ({"tau": -1.0}, 2),  # a bad value reaching a leaf (with its --set origin)
    ({"nope": 1.0}, 1),  # a key nothing takes
    ({"f.tau": 0.3}, 1),  # the parent sets it
    ({"sub": "missing.yaml"}, 2),  # a structural value that cannot load
])
def test_errors_are_those_of_the_scenario_s_own_flatten(top, bad, index):
    scenarios = [{"k": 1.0}] * index + [bad] + [{"k": 3.0}]
    with pytest.raises(DiagramError) as one:
        load_diagram(top, REGISTRY, [bad])
    with pytest.raises(DiagramError) as batch:
        Template(top, REGISTRY).batch(scenarios)
    assert str(batch.value) == str(one.value)
    assert batch.value.scenario == index


def test_the_schema_names_every_key_with_unit_bounds_and_shape(top):
    schema = {p.key: p for p in Template(top, REGISTRY).schema}
    assert schema["k"].level == "top" and schema["k"].default == 2.0
    assert schema["tau"].unit == "s" and schema["tau"].low == 0.0
    assert schema["f/lag.tau_s"].level == "leaf" and schema["f/lag.tau_s"].default == 0.2
    assert schema["f.gain"].level == "subsystem" and schema["f.gain"].default == 1.0
    assert schema["c.value"].shape == (2,)
    assert schema["sub"].structural and schema["simulation.dt"].structural
    assert not schema["k"].structural
    assert "f.tau" not in schema  # its parent sets it: not a key of the batch
