"""The loader: every build-error type names file:line and key; subsystems; overrides."""

from __future__ import annotations

import os
import textwrap

import pytest

from acsflow.blocks.registry import REGISTRY
from acsflow.runtime.errors import DiagramError
from acsflow.runtime.graph import resolve
from acsflow.runtime.loader import PortRef, load_diagram

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def write(folder, name: str, text: str) -> str:
    path = os.path.join(str(folder), name)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(textwrap.dedent(text).lstrip("\n"))
    return path


def load(path, **kw):
    return load_diagram(path, REGISTRY, **kw)


GOOD = """
schema: 1
diagram: good
parameters:
  gain_k: 3.0
blocks:
  c: {type: Constant, params: {value: 2.0}}
  g: {type: Gain, params: {k: $gain_k}}
  lag: {type: FirstOrderLag, params: {tau_s: 0.5}}
connections:
  - c.y -> g.u
  - g.y -> lag.u
simulation: {dt: 0.01, duration: 0.1}
"""


def test_good_diagram_loads(tmp_path):
    d = load(write(tmp_path, "good.yaml", GOOD))
    assert list(d.nodes) == ["c", "g", "lag"]
    assert d.nodes["g"].params[0]["k"] == 3.0
    assert d.simulation.dt == 0.01 and d.batch == 1


# ----- one test per error type: file:line and key in the message -----------------------
def test_unknown_block_type_suggests(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("type: Gain,", "type: Gian,"))
    with pytest.raises(DiagramError, match=r"d\.yaml:7: blocks\.g\.type: unknown block type "
                                           r"'Gian' \(did you mean 'Gain'\?\)"):
        load(p)


def test_unknown_port_suggests(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("- g.y -> lag.u", "- g.yy -> lag.u"))
    with pytest.raises(DiagramError, match=r"d\.yaml:11: connections\[1\]: Gain 'g' has no "
                                           r"output 'yy' \(did you mean 'y'\?\)"):
        load(p)


def test_unknown_input_port_suggests(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("- c.y -> g.u", "- c.y -> g.uu"))
    with pytest.raises(DiagramError, match=r"d\.yaml:10: connections\[0\]: Gain 'g' has no "
                                           r"input 'uu' \(did you mean 'u'\?\)"):
        load(p)


def test_unknown_parameter_suggests(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("{tau_s: 0.5}", "{tau: 0.5}"))
    with pytest.raises(DiagramError, match=r"d\.yaml:8: blocks\.lag\.params\.tau: unknown "
                                           r"parameter 'tau' of FirstOrderLag "
                                           r"\(did you mean 'tau_s'\?\)"):
        load(p)


def test_parameter_out_of_bounds(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("{tau_s: 0.5}", "{tau_s: 0}"))
    with pytest.raises(DiagramError, match=r"d\.yaml:8: blocks\.lag\.params\.tau_s: parameter "
                                           r"'tau_s' of FirstOrderLag must be > 0, got 0"):
        load(p)


def test_parameter_nan_refused(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("{value: 2.0}", "{value: .nan}"))
    with pytest.raises(DiagramError, match=r"d\.yaml:6: blocks\.c\.params\.value: .*finite"):
        load(p)


def test_unknown_top_level_key_suggests(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("simulation:", "simulaton:"))
    with pytest.raises(DiagramError, match=r"d\.yaml:12: simulaton: unknown key "
                                           r"\(did you mean 'simulation'\?\)"):
        load(p)


def test_unknown_simulation_key(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("duration: 0.1", "duraton: 0.1"))
    with pytest.raises(DiagramError, match=r"d\.yaml:12: simulation\.duraton: unknown key "
                                           r"\(did you mean 'duration'\?\)"):
        load(p)


def test_bad_schema(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("schema: 1", "schema: 2"))
    with pytest.raises(DiagramError, match=r"d\.yaml:1: schema: schema must be 1, got 2"):
        load(p)


def test_missing_schema(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("schema: 1\n", ""))
    with pytest.raises(DiagramError, match=r"d\.yaml.*schema must be 1, got None"):
        load(p)


def test_subsystem_including_itself(tmp_path):
    write(tmp_path, "a.yaml", """
        schema: 1
        blocks:
          inner: {type: b.yaml}
        """)
    write(tmp_path, "b.yaml", """
        schema: 1
        blocks:
          c: {type: Constant}
          back: {type: a.yaml}
        """)
    with pytest.raises(DiagramError, match=r"b\.yaml:4: blocks\.back: subsystem includes "
                                           r"itself: a\.yaml -> b\.yaml -> a\.yaml"):
        load(os.path.join(tmp_path, "a.yaml"))


def test_subsystem_file_not_found(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("type: Gain,", "type: missing.yaml,"))
    with pytest.raises(DiagramError, match=r"d\.yaml:7: blocks\.g\.type: subsystem file "
                                           r"not found"):
        load(p)


def test_unknown_param_reference_suggests(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("{k: $gain_k}", "{k: $gain}"))
    with pytest.raises(DiagramError, match=r"d\.yaml:7: blocks\.g\.params\.k: missing "
                                           r"parameter '\$gain': d\.yaml declares no "
                                           r"parameter 'gain' \(did you mean 'gain_k'\?\)"):
        load(p)


def test_python_tag_refused_without_executing(tmp_path):
    marker = tmp_path / "executed"
    p = write(tmp_path, "d.yaml", GOOD.replace(
        "{value: 2.0}", f"{{value: !!python/object/apply:os.system ['touch {marker}']}}"))
    with pytest.raises(DiagramError, match=r"d\.yaml:6: .*python/object"):
        load(p)
    assert not marker.exists()


def test_yaml_alias_refused(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("gain_k: 3.0", "gain_k: &three 3.0")
              .replace("{value: 2.0}", "{value: *three}"))
    with pytest.raises(DiagramError, match=r"d\.yaml:6: YAML aliases .* are not supported"):
        load(p)


def test_duplicate_key_refused(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace(
        "  lag: {type: FirstOrderLag", "  g: {type: Gain}\n  lag: {type: FirstOrderLag"))
    with pytest.raises(DiagramError, match=r"d\.yaml:8: duplicate key 'g'"):
        load(p)


def test_invalid_yaml_names_line(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("{value: 2.0}", "{value: [2.0}"))
    with pytest.raises(DiagramError, match=r"d\.yaml:6"):
        load(p)


def test_bad_wire_syntax(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("- c.y -> g.u", "- c.y => g.u"))
    with pytest.raises(DiagramError, match=r"d\.yaml:10: connections\[0\]: expected "
                                           r"'a\.port -> b\.port'"):
        load(p)


def test_several_errors_in_one_diagram_error(tmp_path):
    text = (GOOD.replace("type: Gain,", "type: Gian,")
            .replace("{tau_s: 0.5}", "{tau_s: -1}")
            .replace("simulation:", "simulaton:"))
    with pytest.raises(DiagramError) as info:
        load(write(tmp_path, "d.yaml", text))
    problems = [f"{w}: {m}" for w, m in info.value.problems]
    assert len(problems) >= 3
    assert any("d.yaml:7: blocks.g.type: unknown block type 'Gian'" in p for p in problems)
    assert any("d.yaml:8: blocks.lag.params.tau_s" in p for p in problems)
    assert any("d.yaml:12: simulaton: unknown key" in p for p in problems)
    assert str(info.value).count("\n") == len(problems) - 1  # one line per problem


# ----- subsystems ---------------------------------------------------------------------
SUB = """
schema: 1
parameters:
  k: 2.0
inports:
  u: [amp.u]
outports:
  y: amp.y
blocks:
  amp: {type: Gain, params: {k: $k}}
"""

TOP = """
schema: 1
diagram: top
parameters:
  outer_k: 5.0
blocks:
  src: {type: Constant, params: {value: 1.5}}
  sub: {type: sub.yaml, params: {k: $outer_k}}
  plain: {type: sub.yaml}
  lag: {type: FirstOrderLag}
connections:
  - src.y -> sub.u
  - sub.y -> plain.u
  - plain.y -> lag.u
simulation: {dt: 0.01, duration: 0.1}
log: {signals: [sub.y, plain/amp.y, lag.y]}
"""


def subsystem_files(tmp_path):
    write(tmp_path, "sub.yaml", SUB)
    return write(tmp_path, "top.yaml", TOP)


def test_subsystem_flattening_gives_paths_and_leaf_wires(tmp_path):
    d = load(subsystem_files(tmp_path))
    assert sorted(d.nodes) == ["lag", "plain/amp", "src", "sub/amp"]
    pairs = {(str(w.src), str(w.dst)) for w in d.wires}
    assert pairs == {("src.y", "sub/amp.u"), ("sub/amp.y", "plain/amp.u"),
                     ("plain/amp.y", "lag.u")}
    # a subsystem outport logged by its outer name resolves to the leaf port
    assert dict(d.log.signals)["sub.y"] == PortRef("sub/amp", "y")


def test_subsystem_parameters_passed_and_defaulted(tmp_path):
    d = load(subsystem_files(tmp_path))
    assert d.nodes["sub/amp"].params[0]["k"] == 5.0  # $outer_k passed in
    assert d.nodes["plain/amp"].params[0]["k"] == 2.0  # the subsystem's own default


def test_subsystem_unknown_parameter(tmp_path):
    write(tmp_path, "sub.yaml", SUB)
    p = write(tmp_path, "top.yaml", TOP.replace("{k: $outer_k}", "{kk: $outer_k}"))
    with pytest.raises(DiagramError, match=r"top\.yaml:7: blocks\.sub: .*sub\.yaml has no "
                                           r"parameter 'kk' \(did you mean 'k'\?\)"):
        load(p)


def test_subsystem_unknown_inport(tmp_path):
    write(tmp_path, "sub.yaml", SUB)
    p = write(tmp_path, "top.yaml", TOP.replace("- src.y -> sub.u", "- src.y -> sub.v"))
    with pytest.raises(DiagramError, match=r"top\.yaml:11: connections\[0\]: subsystem 'sub' "
                                           r"has no inport 'v'"):
        load(p)


def test_axis_flattens_wheel(tmp_path):
    d = load(os.path.join(ROOT, "diagrams", "axis.yaml"))
    assert {"wheel/motor", "wheel/rotor", "wheel/emf"} <= set(d.nodes)
    assert d.nodes["wheel/rotor"].params[0]["omega0"] == 25.0
    assert PortRef("wheel/motor", "command") in {w.dst for w in d.wires}


# ----- --set-style overrides ----------------------------------------------------------
def test_overrides_top_subsystem_leaf_and_simulation(tmp_path):
    path = subsystem_files(tmp_path)
    d = load(path, scenarios=[{"outer_k": 7.0, "plain.k": 0.5, "lag.tau_s": 2.0,
                               "simulation.dt": 0.02, "seed": 9}])
    assert d.nodes["sub/amp"].params[0]["k"] == 7.0
    assert d.nodes["plain/amp"].params[0]["k"] == 0.5
    assert d.nodes["lag"].params[0]["tau_s"] == 2.0
    assert d.simulation.dt == 0.02
    assert d.simulation.seeds == (9,)


def test_leaf_override_inside_subsystem(tmp_path):
    d = load(subsystem_files(tmp_path), scenarios=[{"sub/amp.k": -1.0}])
    assert d.nodes["sub/amp"].params[0]["k"] == -1.0


def test_batched_overrides_one_row_per_scenario(tmp_path):
    d = load(subsystem_files(tmp_path), scenarios=[{"outer_k": 1.0}, {"outer_k": 4.0}])
    assert d.batch == 2
    assert [s["k"] for s in d.nodes["sub/amp"].params] == [1.0, 4.0]


def test_unknown_override_suggests(tmp_path):
    with pytest.raises(DiagramError, match=r"--set: lag\.tau: nothing in the diagram takes "
                                           r"this parameter"):
        load(subsystem_files(tmp_path), scenarios=[{"lag.tau": 2.0}])


def test_override_out_of_bounds_names_set(tmp_path):
    with pytest.raises(DiagramError, match=r"top\.yaml:9: blocks\.lag\.params\.tau_s: "
                                           r"parameter 'tau_s' of FirstOrderLag must be > 0, "
                                           r"got -2\.0 \(value from --set lag\.tau_s\)$"):
        load(subsystem_files(tmp_path), scenarios=[{"lag.tau_s": -2.0}])


def test_exponent_without_dot_is_a_number(tmp_path):
    # PyYAML (YAML 1.1) would read 5e-1 as the string '5e-1'.
    d = load(write(tmp_path, "d.yaml", GOOD.replace("{tau_s: 0.5}", "{tau_s: 5e-1}")))
    assert d.nodes["lag"].params[0]["tau_s"] == 0.5


def test_unknown_block_reported_once(tmp_path):
    # the wires and logged signals of a block that failed are not complained about again
    text = GOOD.replace("type: Gain,", "type: Gian,") + "log: {signals: [g.y, lag.y]}\n"
    with pytest.raises(DiagramError) as info:
        load(write(tmp_path, "d.yaml", text))
    assert len(info.value.problems) == 1


def test_unconnected_input(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("  - g.y -> lag.u\n", ""))
    with pytest.raises(DiagramError, match=r"d\.yaml:8: blocks\.lag: input lag\.u is not "
                                           r"connected"):
        resolve(load(p))


def test_input_driven_twice(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("  - g.y -> lag.u\n",
                                               "  - g.y -> lag.u\n  - c.y -> lag.u\n"))
    with pytest.raises(DiagramError, match=r"d\.yaml:12: connections\[2\]: input lag\.u is "
                                           r"driven twice: by g\.y and by c\.y"):
        resolve(load(p))


def test_wire_to_missing_block_suggests(tmp_path):
    p = write(tmp_path, "d.yaml", GOOD.replace("- g.y -> lag.u", "- g.y -> lagg.u"))
    with pytest.raises(DiagramError, match=r"d\.yaml:11: connections\[1\]: unknown block "
                                           r"'lagg' \(did you mean 'lag'\?\)"):
        load(p)


def test_yaml_from_events_equals_pyyamls_own_composer_and_constructor():
    """load_yaml builds data from libyaml's events itself; on every diagram file it equals
    what PyYAML's composer and SafeConstructor make of the same text, with each key's line."""
    import glob

    import yaml

    from acsflow.runtime import yamlfile

    files = glob.glob(os.path.join(ROOT, "diagrams", "**", "*.yaml"), recursive=True)
    assert files
    for path in files:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        ours = yamlfile.load_yaml(path)
        assert ours == yaml.load(text, Loader=yamlfile._Loader), path  # noqa: S506
        node = yaml.compose(text, Loader=yamlfile._Loader)
        lines = {k.value: k.start_mark.line + 1 for k, _ in node.value}
        assert ours.lines == lines, path


@pytest.mark.parametrize("value", ["!!timestamp 2001-12-14 schema", "!!int abc", "!!float x1",
                                   "!!bool yes schema"])
def test_explicit_tag_on_a_mismatched_value_is_one_line(tmp_path, value):
    """``!!timestamp``/``!!int``/``!!float``/``!!bool`` on text that is not one: PyYAML's
    constructors raise AttributeError, ValueError or KeyError; the file gets one line naming
    file:line (the bool case: found by the fuzz test on a copy of diagrams/arrays)."""
    from acsflow.runtime.yamlfile import load_yaml

    path = tmp_path / "d.yaml"
    path.write_text(f"schema: 1\ndescription: {value}\n")
    with pytest.raises(DiagramError) as err:
        load_yaml(str(path))
    text = str(err.value)
    assert text.count("\n") == 0 and f"{path}:2" in text and "cannot read the value" in text
