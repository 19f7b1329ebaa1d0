"""Every registered block: complete docstring, documented parameters and ports, a test
file that names it, valid defaults and an example that loads, unknown parameters refused."""

from __future__ import annotations

import inspect
import os
import re

import pytest

from acsflow.blocks import registry
from acsflow.blocks._core import DOC_SECTIONS, REQUIRED, Block
from acsflow.fdi.observers import gru_model, identification, linear, observer, physics, reference
from acsflow.fdi.registry import REGISTRY
from acsflow.runtime.params import ParamError, resolve_params
from acsflow.runtime.units import split_quantities
from acsflow.runtime.yamlfile import load_value

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BLOCKS = sorted(REGISTRY.items())
IDS = [name for name, _ in BLOCKS]


def sections(block: type[Block]) -> dict[str, str]:
    """Numpy-style sections of the docstring: header line, then a line of dashes."""
    lines = inspect.cleandoc(block.__doc__ or "").splitlines()
    found: dict[str, list[str]] = {}
    current = None
    for i, line in enumerate(lines):
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if line.strip() and re.fullmatch(r"-{3,}", nxt.strip()) and len(nxt.strip()) >= len(
                line.strip()):
            current = line.strip()
            found[current] = []
        elif current is not None and not re.fullmatch(r"-{3,}", line.strip()):
            found[current].append(line)
    return {k: "\n".join(v).strip() for k, v in found.items()}


def mentions(text: str, word: str) -> bool:
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(word)}(?![A-Za-z0-9_])", text) is not None


FAMILIES = (*registry.FAMILIES, observer, reference, linear, gru_model, physics, identification)


def test_registry_is_complete():
    for name, block in REGISTRY.items():
        assert name == block.__name__
        assert issubclass(block, Block)
    listed = {b for family in FAMILIES for b in family.BLOCKS}
    assert listed == set(REGISTRY.values())


@pytest.mark.parametrize("family", FAMILIES, ids=[f.__name__ for f in FAMILIES])
def test_every_block_a_family_defines_is_registered(family):
    defined = {obj.__name__ for obj in vars(family).values()
               if isinstance(obj, type) and issubclass(obj, Block)
               and obj.__module__ == family.__name__ and not obj.__name__.startswith("_")}
    assert defined == {b.__name__ for b in family.BLOCKS}, f"{family.__name__}.BLOCKS"


def ports_documented(block: type[Block]) -> dict[str, str]:
    """name -> in|out from the Ports section's ``name : in, ...`` lines."""
    return dict(re.findall(r"^(\w+) : (in|out)\b", sections(block).get("Ports", ""), re.M))


def keeps_state(block: type[Block]) -> bool:
    return bool(block.states) or block.state_size.__func__ is not Block.state_size.__func__


@pytest.mark.parametrize("name,block", BLOCKS, ids=IDS)
def test_sections_match_the_declarations(name, block):
    """Ports: exactly the declared ports, each in or out as declared; Rate: the declared
    kind first (a discrete block names its period parameter); State: ``None`` exactly when
    the block keeps no state, else every declared state named; Parameters: the files too."""
    found = sections(block)
    declared = {**{p.name: "in" for p in block.inputs}, **{p.name: "out" for p in block.outputs}}
    assert ports_documented(block) == declared
    rate = found["Rate"]
    assert rate.split(".")[0].split(",")[0] == block.rate.kind.capitalize(), rate
    if block.rate.kind == "discrete":
        assert mentions(rate, block.rate.period), rate
    assert found["State"].startswith("None") == (not keeps_state(block)), found["State"]
    missing = [s.name for s in block.states if not mentions(found["State"], s.name)]
    missing += [f.name for f in block.files if not mentions(found["Parameters"], f.name)]
    assert not missing, f"{name}: {missing} not documented"


@pytest.mark.parametrize("name,block", BLOCKS, ids=IDS)
def test_docstring_has_every_section(name, block):
    found = sections(block)
    missing = [s for s in DOC_SECTIONS if s not in found]
    assert not missing, f"{name} docstring lacks sections {missing}"
    empty = [s for s in DOC_SECTIONS if not found[s]]
    assert not empty, f"{name} docstring has empty sections {empty}"
    first = inspect.cleandoc(block.__doc__).splitlines()[0]
    assert first.strip() and first not in DOC_SECTIONS  # a summary line comes first


@pytest.mark.parametrize("name,block", BLOCKS, ids=IDS)
def test_every_parameter_documented(name, block):
    text = sections(block).get("Parameters", "")
    missing = [q.name for q in block.params if not mentions(text, q.name)]
    assert not missing, f"{name}: parameters {missing} not in its Parameters section"


@pytest.mark.parametrize("name,block", BLOCKS, ids=IDS)
def test_every_port_documented(name, block):
    text = sections(block).get("Ports", "")
    ports = [p.name for p in (*block.inputs, *block.outputs)]
    missing = [p for p in ports if not mentions(text, p)]
    assert not missing, f"{name}: ports {missing} not in its Ports section"


@pytest.mark.parametrize("name,block", BLOCKS, ids=IDS)
def test_every_block_has_a_test_file_naming_it(name, block):
    parts = block.__module__.removeprefix("acsflow.").split(".")
    package, family = parts[0], parts[-1]  # fdi.observers.linear: tests/fdi/test_linear.py
    path = os.path.join(ROOT, "tests", package, f"test_{family}.py")
    assert os.path.isfile(path), f"{name}: no {os.path.relpath(path, ROOT)}"
    with open(path, encoding="utf-8") as fh:
        assert mentions(fh.read(), name), f"{os.path.relpath(path, ROOT)} never names {name}"


@pytest.mark.parametrize("name,block", BLOCKS, ids=IDS)
def test_defaults_are_valid(name, block):
    for q in block.params:
        if q.default is not REQUIRED:
            assert q.check(q.default) is None, f"{name}.{q.name} default {q.default!r}"


@pytest.mark.parametrize("name,block", BLOCKS, ids=IDS)
def test_example_loads(name, block):
    """The Example section's ``name: {type: X, params: {...}}`` is X with valid params."""
    text = sections(block).get("Example", "")
    snippets = re.findall(r"``(.+?)``", text, flags=re.S)
    specs = [load_value(s) for s in snippets]
    specs = [v for s in specs if isinstance(s, dict) for v in s.values()
             if isinstance(v, dict) and v.get("type") == name]
    assert specs, f"{name}: no ``blk: {{type: {name}, ...}}`` in its Example section"
    for spec in specs:
        given, _, bad = split_quantities(block, dict(spec.get("params") or {}))  # "2 V/rad"
        assert not bad, bad
        values = resolve_params(block, given)
        assert block.check_values(values) is None


@pytest.mark.parametrize("name,block", BLOCKS, ids=IDS)
def test_unknown_parameter_rejected(name, block):
    with pytest.raises(ParamError, match=rf"unknown parameter 'no_such_param' of {name}"):
        resolve_params(block, {"no_such_param": 1.0})
    if block.params:
        near = block.params[0].name + "x"
        with pytest.raises(ParamError, match=rf"did you mean '{block.params[0].name}'"):
            resolve_params(block, {near: 1.0})


class _Undocumented(Block):
    """A summary line.

    Ports
    -----
    u : in

    Parameters
    ----------
    gain : the gain
    """


def test_section_checks_can_fail():
    found = sections(_Undocumented)
    assert set(found) == {"Ports", "Parameters"}
    assert ports_documented(_Undocumented) == {"u": "in"} != {}  # it declares no port
    assert [s for s in DOC_SECTIONS if s not in found] == ["State", "Rate", "Feedthrough",
                                                          "Example"]
    assert mentions(found["Parameters"], "gain") and not mentions(found["Parameters"], "gai")
