"""Property-based fuzzing of `acsflow check` on mutated copies of every file in diagrams/.

Each example copies diagrams/ into a temporary folder (so ``type: wheel.yaml`` references
resolve), mutates one file as data (keys removed, renamed or retyped; values replaced by
strings, lists, NaN, inf, huge or negative numbers, None, dates; connections duplicated,
reversed or dangling; subsystems nested deeply or including themselves) and sometimes as
text (YAML anchors and aliases, tags such as ``!!python/object/apply:os.system``, cuts,
control characters), then runs ``acsflow check`` on it. The contract: within a time bound,
exit 0 (stdout ends ``ok: <file>``) or exit 2 with every stderr line of the form
``acsflow: error: <file>[:<line>]: ...`` naming a real file; never a traceback, never a
Python exception name (that would mean the loader did not validate), never a hang, never
code run by a YAML tag (a marker file stays absent).

Every stderr line must also be true: a follow-up that contradicts the files (``unknown
block 'X'`` for a block X that the file has, ``subsystem 'S' has no outport 'P'`` for an
outport S's file declares) is counted as false (:func:`false_followups`). Then one mutant
per known cause (a self-including subsystem, a missing ``$param``, a bad value inside a
subsystem used three times, a block that is not a mapping, a file cut before ``blocks:``,
...) must give exactly one line with file:line; bad output paths (``--out``, ``--rerun``,
``--checkpoint``) must be refused in one line before anything is loaded or simulated;
interrupted runs leave only ``NAME.partial.npz``, which ``acsflow rerun`` calls partial.

Deterministic (seeded mutants, ``derandomize=True``), a fixed budget; a hang bound (SIGALRM,
TIME_BOUND_S) per check, no other timing (a loaded machine must not fail the test).
"""

from __future__ import annotations

import datetime
import glob
import math
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import traceback
import warnings

import numpy as np
import pytest
import yaml
from faults import FullFile, enospc, own_module
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from acsflow.blocks.registry import REGISTRY
from acsflow.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DIAGRAM_DIR = os.path.join(ROOT, "diagrams")
FILES = sorted(os.path.relpath(p, DIAGRAM_DIR)
               for p in glob.glob(os.path.join(DIAGRAM_DIR, "**", "*.yaml"), recursive=True)
               if not p.startswith(os.path.join(DIAGRAM_DIR, "scenarios")))  # not diagrams
EXAMPLES = 500          # mutated diagrams checked in process (+ 6 in subprocesses)
COUNTED = 400           # seeded mutants whose tracebacks, hangs and false lines are counted
TIME_BOUND_S = 10.0     # one `acsflow check`, in process (SIGALRM) or in a subprocess
MARKER = "FUZZ_MARKER_RAN"

LINE = re.compile(r"^acsflow: error: (?P<file>[^:\n]+?)(?::(?P<line>[1-9][0-9]*))?: (?P<msg>\S.*)$")
# A message naming a Python exception means that something was not validated.
# (block type names such as PointingError are words of the diagram, not exceptions)
BLOCK_NAMES = "|".join(sorted(__import__("acsflow.registry", fromlist=["REGISTRY"]).REGISTRY))
GENERIC = re.compile(
    rf"Traceback|internal error|\b(?!(?:{BLOCK_NAMES})\b)[A-Z][A-Za-z]*"
    r"(?:Error|Exception|Warning)\b(?!\w)"
    r"|object has no attribute|unhashable|not subscriptable|NoneType|is not iterable"
    r"|unsupported operand"
    r"|positional argument|referenced before assignment|can't multiply|not supported between"
)

# ----- the mutator (plain Python on a random.Random, so hypothesis or a seed drives it) ----
WORDS = ["x", "", "1abc", "a.b", "a/b", "$k", "blocks", "type", "params", "schema",
         "simulation", "connections", "inports", "outports", "log", "dt", "duration",
         "seed", "every", "signals", "value", "to", "rk4", "all", "ünï", "<<", "~", "null"]
VALUES = [
    "text", "", "$nope", "$", "$inertia", "$dt", "all", "rk4", "euler", "a.b", "a.b -> c.d",
    "wheel.yaml", "nope.yaml", "../x.yaml", "/etc/passwd", "1e-3", "0x1F", "Constant", "Gain",
    [], [1, 2], [[1], [2, 3]], [[1, 2], [3, 4]], ["a", "b"], [None], [[[[[1]]]]],
    {}, {"a": 1}, {"type": "Gain"}, {"to": ["x.y"], "value": 1},
    math.nan, math.inf, -math.inf, 1e308, -1e308, 10**400, -(10**400), 2**63, 2**64,
    -1, -1e9, 0, 0.0, -0.0, 5e-324, 1e-300, 1e300, 3, 36, 0.5, True, False, None,
    datetime.date(2020, 1, 1), datetime.datetime(2020, 1, 1, 12, 0),
    [math.nan, 1.0], [math.inf], [10**400], [-1.0, -2.0], [[0.0, 1.0, -8.0]],
    [[0.0, 1.0, 2.0], [3.0, 2.0]], [[1.0, 0.5, 4.0]], list(range(200)),
]
TAGS = [
    f'!!python/object/apply:os.system ["touch {MARKER}"]',
    f'!!python/object/new:os.system ["touch {MARKER}"]',
    f"!!python/object/apply:subprocess.call [[touch, {MARKER}]]",
    "!!python/name:os.system", "!!python/module:os", "!!python/tuple [1, 2]",
    "!ruby/object {}", "!custom 1", "!!binary aGVsbG8=", "!!set {a, b}",
    "!!timestamp 2001-12-14", "!!omap [a: 1, b: 2]", "!!pairs [a: 1]", "!!float nan",
    "!!int 0x1F", "!!str 1", "!!bool yes", "!!null ''", "!!map {a: 1}", "!!seq [1]",
    "!<tag:yaml.org,2002:python/object/apply:os.system> [touch X]", "!!merge x",
    "1" * 5000, "2001-13-45", "2001-02-29 25:61:61", "0o999", "0b102", "1_000", ".NaN", "-.inf",
    "0x" + "f" * 400, "1e99999", "[1, 2", "{a: 1", "'unclosed", "*alias", "&anchor", "|", ">-",
]


def positions(node, out=None):
    """Every (container, key) in a YAML data tree."""
    out = [] if out is None else out
    if isinstance(node, dict):
        for k in list(node):
            out.append((node, k))
            positions(node[k], out)
    elif isinstance(node, list):
        for i in range(len(node)):
            out.append((node, i))
            positions(node[i], out)
    return out


NUMBERS = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1.7e308, 10**400, 2**63, -(2**63),
           -1, -1e9, 0, 0.0, -0.0, 5e-324, 1e-300, 1e300, 1e15, 0.5, 3, 36, 1, True, None,
           [], [0.0], [math.nan], [1e308, 1e308], [-1.0], [[1.0, 2.0, -3.0]], [[0.0, 1e300, 1.0]]]


def pick_value(rnd: random.Random, old):
    roll = rnd.random()
    if roll < 0.3 or (roll < 0.6 and isinstance(old, int | float)):
        return rnd.choice(NUMBERS)
    if roll < 0.6:
        return rnd.choice(VALUES)
    if roll < 0.7:
        return [old]
    if roll < 0.8:
        return {"value": old}
    if isinstance(old, int | float) and not isinstance(old, bool):
        return rnd.choice([-old, old * 1e300, old * 1e-300, old + 0.5, -1, 0])
    if isinstance(old, str):
        return rnd.choice([old[:-1], old + "x", old.upper(), "$" + old, old + ".yaml", old * 50])
    return rnd.choice(VALUES)


def leaf_ports(blocks) -> tuple[list[str], list[str]]:
    """``block.port`` outputs and inputs of the registered blocks in a ``blocks`` table."""
    outs, ins = [], []
    for name, spec in (blocks or {}).items() if isinstance(blocks, dict) else ():
        kind = spec.get("type") if isinstance(spec, dict) else None
        block = REGISTRY.get(kind) if isinstance(kind, str) else None
        if block is not None:
            outs += [f"{name}.{o.name}" for o in block.outputs]
            ins += [f"{name}.{i.name}" for i in block.inputs]
    return outs, ins


def mutate_data(rnd: random.Random, data, own: str) -> list[tuple[str, str]]:
    """Mutate ``data`` in place; return extra files (name, text) it refers to."""
    extra: list[tuple[str, str]] = []
    where = positions(data)
    op = rnd.choice(["remove", "rename", "retype", "value", "value", "value", "conn", "conn",
                     "subsystem", "params", "params", "params", "sim", "number", "number"])
    if op == "number":  # a numeric leaf anywhere (parameters, params, simulation, rows)
        numeric = [(b, k) for b, k in where
                   if isinstance(b[k], int | float) and not isinstance(b[k], bool)]
        if numeric:
            box, key = rnd.choice(numeric)
            box[key] = rnd.choice(NUMBERS)
        return extra
    blocks = data.get("blocks") if isinstance(data, dict) else None
    conns = data.get("connections") if isinstance(data, dict) else None
    if op in ("remove", "rename", "retype", "value") and where:
        box, key = rnd.choice(where)
        if op == "remove":
            del box[key]
        elif op == "rename" and isinstance(box, dict):
            word = rnd.choice(WORDS + [str(key)[:-1], str(key) + "_", str(key).upper()])
            if word not in box:
                box[word] = box.pop(key)
        elif op == "retype" and isinstance(box, dict):
            new = rnd.choice([1, 2.5, True, False, None, -7, 10**30, math.nan])
            if new not in box:
                box[new] = box.pop(key)
        else:
            box[key] = pick_value(rnd, box[key])
    elif op == "conn" and isinstance(conns, list) and conns:
        i = rnd.randrange(len(conns))
        text = conns[i]
        kind = rnd.choice(["dup", "reverse", "dangling", "malformed", "rewire", "rewire", "rewire"])
        ports = leaf_ports(blocks)
        if kind == "rewire" and isinstance(text, str) and "->" in text and ports[0] and ports[1]:
            a, _, b = (x.strip() for x in text.partition("->"))
            if rnd.random() < 0.5:
                a = rnd.choice(ports[0])
            else:
                b = rnd.choice(ports[1])
            conns[i] = f"{a} -> {b}"
        elif kind == "dup":
            conns.insert(rnd.randrange(len(conns) + 1), text)
        elif kind == "reverse" and isinstance(text, str) and "->" in text:
            a, _, b = text.partition("->")
            conns[i] = f"{b.strip()} -> {a.strip()}"
        elif kind == "dangling" and isinstance(text, str):
            conns[i] = rnd.choice([
                re.sub(r"^\s*\w+", "ghost", text), re.sub(r"\.\w+\s*$", ".nope", text),
                text + " -> c.d", text.replace(" ", ""), text.replace(".", "", 1),
                text.split("->")[0] + "->", "-> " + text, text.replace("->", "=>"),
            ])
        else:
            conns[i] = rnd.choice(["a -> b", "", "->", " . -> . ", 1, None, ["a.b", "c.d"]])
    elif op == "subsystem" and isinstance(blocks, dict) and blocks:
        name = rnd.choice(list(blocks))
        kind = rnd.choice(["self", "self", "mutual", "deep", "missing", "not-a-diagram"])
        spec = {"type": None}
        if kind == "self":
            spec["type"] = rnd.choice([own, "./" + own, "../" + os.path.basename(
                os.path.dirname(os.path.abspath(own))) + "/" + own])
        elif kind == "mutual":
            extra.append(("mutual_b.yaml",
                          f"schema: 1\nblocks:\n  back: {{type: {os.path.basename(own)}}}\n"))
            spec["type"] = "mutual_b.yaml"
        elif kind == "deep":
            depth = rnd.choice([1, 3, 15, 16, 17, 40])
            for d in range(depth):
                inner = f"{{type: deep_{d + 1}.yaml}}" if d + 1 < depth else "{type: Gain}"
                port = "inner.u" if d + 1 < depth else "inner.u"
                extra.append((f"deep_{d}.yaml",
                              f"schema: 1\ninports: {{u: [{port}]}}\noutports: {{y: inner.y}}\n"
                              f"blocks:\n  inner: {inner}\n"))
            spec["type"] = "deep_0.yaml"
        elif kind == "missing":
            spec["type"] = rnd.choice(["nope.yaml", "/nonexistent/x.yml", "dir.yaml", ".yaml"])
        else:
            body = rnd.choice(["- 1\n- 2\n", "", "null\n", "just text\n", "schema: 1\n",
                               "schema: 1\nblocks: {g: {type: Gain}}\noutports: {y: [g.y]}\n",
                               "\x00\x01binary"])
            extra.append(("odd.yaml", body))
            spec["type"] = "odd.yaml"
        if rnd.random() < 0.5:
            spec["params"] = rnd.choice([{}, {"k": 1}, {"omega0": "$omega0"}, None, [1]])
        blocks[name] = spec
    elif op == "sim" and isinstance(data, dict):
        section, key = rnd.choice([("simulation", "dt"), ("simulation", "duration"),
                                   ("simulation", "seed"), ("simulation", "integrator"),
                                   ("log", "every"), ("log", "signals"), ("parameters", "dt")])
        box = data.setdefault(section, {})
        if isinstance(box, dict):
            box[key] = rnd.choice(NUMBERS + VALUES)
    elif op == "params" and isinstance(blocks, dict) and blocks:
        spec = blocks[rnd.choice(list(blocks))]
        if isinstance(spec, dict):
            params = spec.setdefault("params", {})
            if isinstance(params, dict):
                kind = spec.get("type")
                block = REGISTRY.get(kind) if isinstance(kind, str) else None
                names = [q.name for q in block.params] if block else []
                key = rnd.choice(names + list(params) + ["inertia", "period_s", "zz"])
                params[key] = rnd.choice(NUMBERS + VALUES)
    return extra


def mutate_text(rnd: random.Random, text: str) -> str:
    """Raw mutations that data cannot express: tags, anchors/aliases, cuts, odd bytes."""
    lines = text.splitlines()
    values = [i for i, ln in enumerate(lines)
              if re.search(r":\s+\S", ln) and not ln.lstrip().startswith("#")]
    op = rnd.choice(["tag", "tag", "alias", "alias", "cut", "bytes", "deep", "dupkey", "multi",
                     "laughs", "indent", "complexkey"])
    if op == "tag" and values:
        i = rnd.choice(values)
        tag = rnd.choice(TAGS)
        where = rnd.random()
        if where < 0.6:
            lines[i] = re.sub(r":\s+.*$", ": " + tag, lines[i], count=1)
        elif where < 0.8:
            lines[i] = re.sub(r"^(\s*)[^:\s]+:", lambda m: m.group(1) + "? " + tag + "\n"
                              + m.group(1) + ":", lines[i], count=1)
        else:
            head = "--- " + tag if rnd.random() < 0.5 else "%TAG !e! tag:example.com,2000:"
            lines.insert(0, head)
    elif op == "alias" and len(values) >= 2:
        i, j = sorted(rnd.sample(values, 2))
        lines[i] = re.sub(r":\s+", ": &a1 ", lines[i], count=1)
        lines[j] = re.sub(r":\s+.*$", rnd.choice([": *a1", ": [*a1, *a1]", ": *undefined"]),
                          lines[j], count=1)
        if rnd.random() < 0.3:
            lines.insert(j, re.match(r"^\s*", lines[j]).group(0) + "<<: *a1")
    elif op == "cut" and text:
        return text[: rnd.randrange(len(text))]
    elif op == "bytes" and lines:
        i = rnd.randrange(len(lines))
        lines[i] = lines[i] + rnd.choice(["\x00", "\x07", "\ufeff", "\t", "\x1b[31m", "\u2028",
                                          " # \udcff"[:3], "\\", "'", '"', "{", "[", "&", "*",
                                          "|", ">", "%", "@", "`"])
    elif op == "deep":
        n = rnd.choice([50, 500, 5000])
        lines.append("description: " + "[" * n + "]" * n)
    elif op == "dupkey" and values:
        i = rnd.choice(values)
        lines.insert(i, lines[i])
    elif op == "multi":
        lines.append(rnd.choice(["---", "--- \nschema: 1", "...", "--- !!python/none"]))
    elif op == "laughs":
        lines = ["a: &a [x, x, x, x, x, x, x, x, x]", "b: &b [*a, *a, *a, *a, *a, *a, *a, *a]",
                 "c: &c [*b, *b, *b, *b, *b, *b, *b, *b]", "d: [*c, *c, *c, *c, *c, *c, *c]",
                 *lines]
    elif op == "indent" and lines:
        i = rnd.randrange(len(lines))
        lines[i] = rnd.choice(["   ", "\t", " "]) + lines[i]
    elif op == "complexkey" and values:
        i = rnd.choice(values)
        lines[i] = re.sub(r"^(\s*)[^:\s]+:", lambda m: m.group(1) + "? [a, b]\n" + m.group(1)
                          + ":", lines[i], count=1)
    return "\n".join(lines) + "\n"


def dump(data) -> str:
    return yaml.dump(data, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), sort_keys=False,
                     allow_unicode=True, width=10_000)


def make_case(rnd: random.Random, folder: str, rel: str) -> str:
    """Copy diagrams/ into ``folder``, mutate ``rel`` there (and maybe a sibling); return it."""
    shutil.copytree(DIAGRAM_DIR, folder, dirs_exist_ok=True)
    targets = [rel]
    if len(FILES) > 1 and rnd.random() < 0.25:
        targets.append(rnd.choice([f for f in FILES if f != rel]))
    for t in targets:
        path = os.path.join(folder, t)
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        data = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
        extra = []
        for _ in range(rnd.choice([1, 1, 1, 2, 3, 4])):
            extra += mutate_data(rnd, data, os.path.basename(t))
        text = dump(data)
        if rnd.random() < 0.35:
            text = mutate_text(rnd, text)
        with open(path, "w", encoding="utf-8", errors="surrogatepass") as fh:
            fh.write(text)
        for name, body in extra:
            with open(os.path.join(os.path.dirname(path), name), "w", encoding="utf-8") as fh:
                fh.write(body)
    os.makedirs(os.path.join(folder, "dir.yaml"), exist_ok=True)
    return os.path.join(folder, rel)


# ----- the contract -----------------------------------------------------------------------
def assert_contract(code: int, out: str, err: str, path: str, folder: str) -> None:
    with open(path, "rb") as fh:
        shown = fh.read().decode("utf-8", "replace")
    context = f"\n--- {path}\n{shown[:3000]}\n--- stderr\n{err}"
    assert not os.path.exists(os.path.join(folder, MARKER)), "a YAML tag ran code" + context
    assert not os.path.exists(MARKER), "a YAML tag ran code" + context
    assert "Traceback" not in err + out, context
    if code == 0:
        assert err == "", context
        assert out.rstrip().endswith(f"ok: {path}"), context
        return
    assert code == 2, f"exit {code}" + context
    assert out == "", context
    lines = err.splitlines()
    assert lines, context
    for line in lines:
        m = LINE.match(line)
        assert m, f"not 'acsflow: error: <file>[:<line>]: ...': {line!r}" + context
        assert os.path.isfile(m["file"]), f"no such file named: {line!r}" + context
        if m["line"]:
            with open(m["file"], "rb") as fh:
                n_lines = fh.read().count(b"\n") + 1
            assert int(m["line"]) <= n_lines, f"line beyond the file: {line!r}" + context
        assert not GENERIC.search(m["msg"]), f"unvalidated input: {line!r}" + context


class Hang(BaseException):
    """Raised by SIGALRM: not an Exception, so the CLI's catch-all cannot swallow it."""


def _alarm(signum, frame):
    raise Hang(f"acsflow check took longer than {TIME_BOUND_S} s")


def check_in_process(capsys, path: str) -> tuple[int, str, str]:
    capsys.readouterr()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, TIME_BOUND_S)
    try:
        with warnings.catch_warnings():
            # A warning would be an extra, unformatted stderr line in a real process.
            warnings.simplefilter("error")
            code = main(["check", path])
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    out, err = capsys.readouterr()
    return code, out, err


def debug_traceback(path: str) -> str:
    """The traceback behind a generic message (ACSFLOW_DEBUG=1 re-raises), for the report."""
    os.environ["ACSFLOW_DEBUG"] = "1"
    try:
        main(["check", path])
    except Exception:  # noqa: BLE001 - only shown in a failure message
        return traceback.format_exc()
    finally:
        del os.environ["ACSFLOW_DEBUG"]
    return ""


STATS = {"examples": 0, "exit0": 0, "exit2": 0}


@pytest.fixture
def in_tmp_cwd(tmp_path, monkeypatch):
    """Relative MARKER paths land in tmp_path, where the contract looks for them."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_fuzz_check_never_crashes(capsys, in_tmp_cwd):
    assert FILES, "diagrams/ has no .yaml file"

    @settings(max_examples=EXAMPLES, derandomize=True, database=None, deadline=None,
              phases=(Phase.explicit, Phase.generate, Phase.shrink),
              suppress_health_check=[HealthCheck.function_scoped_fixture,
                                     HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(rel=st.sampled_from(FILES), seed=st.integers(0, 2**32 - 1))
    def one(rel, seed):
        rnd = random.Random(seed)
        with tempfile.TemporaryDirectory(dir=str(in_tmp_cwd)) as folder:
            path = make_case(rnd, folder, rel)
            code, out, err = check_in_process(capsys, path)
            try:
                assert_contract(code, out, err, path, folder)
            except AssertionError as exc:
                raise AssertionError(f"{exc}\n{debug_traceback(path)}") from None
            STATS["examples"] += 1
            STATS["exit0" if code == 0 else "exit2"] += 1

    STATS.update(examples=0, exit0=0, exit2=0)
    one()
    assert STATS["examples"] >= EXAMPLES, STATS
    # The mutations must mostly break the diagrams, and the fuzzer must still reach exit 0.
    assert STATS["exit2"] > STATS["examples"] // 2, STATS
    print(f"fuzz: {STATS}")


# ----- follow-up lines that contradict the files ------------------------------------------
def _data(path):
    try:
        with open(path, "rb") as fh:
            data = yaml.load(fh, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except Exception:  # noqa: BLE001 - unparsable here: the loader said so itself
        return None
    return data if isinstance(data, dict) else None


def _blocks(data) -> dict:
    blocks = data.get("blocks") if isinstance(data, dict) else None
    return blocks if isinstance(blocks, dict) else {}


def _sub_file(file, spec):
    kind = spec.get("type") if isinstance(spec, dict) else None
    if isinstance(kind, str) and kind.endswith((".yaml", ".yml")):
        sub = os.path.join(os.path.dirname(file), kind)
        return sub if os.path.isfile(sub) else None
    return None


def _has_block(file, path: str, depth: int = 0) -> bool:
    """``path`` (``a/b/c``) names a block of ``file`` (through its subsystem files)."""
    head, _, rest = path.partition("/")
    blocks = _blocks(_data(file))
    if head not in blocks:
        return False
    if not rest:
        return True
    sub = _sub_file(file, blocks[head])
    return sub is not None and depth < 20 and _has_block(sub, rest, depth + 1)


def false_followups(err: str) -> list[str]:
    """The stderr lines that claim something the files contradict."""
    bad = []
    for line in err.splitlines():
        m = LINE.match(line)
        if not m or not os.path.isfile(m["file"]):
            continue
        unknown = re.search(r"unknown block '([^']+)'", m["msg"])
        if unknown and _has_block(m["file"], unknown.group(1)):
            bad.append(line)
        port = re.search(r"subsystem '([^']+)' has no (outport|inport) '([^']+)'", m["msg"])
        if port:
            name, kind, which = port.groups()
            spec = _blocks(_data(m["file"])).get(name.rpartition("/")[2])
            sub = _sub_file(m["file"], spec) if spec is not None else None
            table = (_data(sub) or {}).get(f"{kind}s") if sub else None
            if isinstance(table, dict) and which in table:
                bad.append(line)
    return bad


def test_false_followups_oracle_can_fail(tmp_path):
    """The oracle flags lines that contradict the files (else counting 0 proves nothing)."""
    folder = tmp_path / "d"
    shutil.copytree(DIAGRAM_DIR, folder)
    axis = str(folder / "axis.yaml")
    lies = [f"acsflow: error: {axis}:40: connections[0]: unknown block 'pid'",
            f"acsflow: error: {axis}:70: log.signals[0]: unknown block 'wheel/rotor'",
            f"acsflow: error: {axis}:40: connections[1]: subsystem 'wheel' has no outport "
            "'speed'"]
    truths = [f"acsflow: error: {axis}:40: connections[0]: unknown block 'ghost'",
              f"acsflow: error: {axis}:40: connections[1]: subsystem 'wheel' has no outport "
              "'nope'"]
    assert false_followups("\n".join(lies + truths)) == lies


def count_one(counts: dict, examples: list, label: str, run, check):
    """One counted mutant: ``run()`` gives (code, out, err), ``check(code, out, err)``
    asserts the contract. Hangs, broken contracts ("tracebacks") and false follow-up
    lines are counted; (code, err), or None after a hang."""
    counts["mutants"] += 1
    try:
        code, out, err = run()
    except Hang:
        counts["hangs"] += 1
        examples.append(f"{label}: hang")
        return None
    try:
        check(code, out, err)
    except AssertionError as exc:
        counts["tracebacks"] += 1
        examples.append(f"{label}: {str(exc)[:400]}")
    lies = false_followups(err)
    counts["false_followups"] += len(lies)
    examples += [f"{label}: false follow-up: {x}" for x in lies]
    return code, err


def test_fuzz_counts_no_traceback_hang_or_false_line(capsys, in_tmp_cwd):
    """COUNTED seeded mutants: each must meet the contract; tracebacks (a Python exception
    or a malformed line), hangs and false follow-up lines are counted, all must be 0."""
    counts = {"mutants": 0, "exit0": 0, "exit2": 0, "tracebacks": 0, "hangs": 0,
              "false_followups": 0, "more_than_3_lines": 0}
    examples = []
    for seed in range(COUNTED):
        rnd = random.Random(10_000 + seed)
        rel = FILES[seed % len(FILES)]
        with tempfile.TemporaryDirectory(dir=str(in_tmp_cwd)) as folder:
            path = make_case(rnd, folder, rel)
            done = count_one(counts, examples, f"seed {seed}",
                             lambda p=path: check_in_process(capsys, p),
                             lambda c, o, e, p=path, f=folder: assert_contract(c, o, e, p, f))
            if done is None:
                continue
            code, err = done
            counts["exit0" if code == 0 else "exit2"] += 1
            counts["more_than_3_lines"] += len(err.splitlines()) > 3
    print(f"fuzz counts: {counts}")
    assert counts["tracebacks"] == counts["hangs"] == counts["false_followups"] == 0, \
        (counts, examples[:5])
    assert counts["exit2"] > counts["mutants"] // 2 and counts["exit0"] > 0, counts


# ----- one line per cause -----------------------------------------------------------------
def _edit(folder, rel, old, new, count=1):
    path = os.path.join(folder, rel)
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    assert old in text, (rel, old)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text.replace(old, new, count))


def _set(folder, rel, key, value):
    path = os.path.join(folder, rel)
    with open(path, encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    data[key] = value
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(dump(data))


def _cut_before_blocks(folder, rel):
    path = os.path.join(folder, rel)
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text[:text.index("\nblocks:") + 1])


CAUSES = {
    # name: (file checked, extra argv, edit(folder), what the one line says)
    "self-including subsystem": (
        "axis.yaml", [], lambda f: _edit(f, "axis.yaml", "type: wheel.yaml", "type: axis.yaml"),
        "includes itself"),
    "mutually including subsystems": (
        "acs.yaml", [], lambda f: _edit(f, "wheel.yaml", "type: Rotor", "type: acs.yaml"),
        "includes itself"),
    "missing $param at a leaf": (
        "axis.yaml", [], lambda f: _edit(f, "axis.yaml", "kd: $kd", "kd: $kdd"),
        "missing parameter '$kdd'"),
    "missing $param passed to a subsystem": (
        "setpoint.yaml", [], lambda f: _edit(f, "setpoint.yaml", "kd: $kd", "kd: $kdd"),
        "missing parameter '$kdd'"),
    "missing $param inside a subsystem used 3 times": (
        "acs.yaml", [], lambda f: _edit(f, "wheel.yaml", "omega0: $omega0}", "omega0: $omg}"),
        "missing parameter '$omg'"),
    "--set a string into a subsystem's leaf": (
        "axis.yaml", ["--set", "wheel/rotor.omega0=abc"], lambda f: None, "expected a number"),
    "--set NaN into a subsystem's leaf": (
        "axis.yaml", ["--set", "wheel/rotor.omega0=.nan"], lambda f: None, "must be finite"),
    "--set dt=0 (used by every wheel)": (
        "acs.yaml", ["--set", "dt=0"], lambda f: None, "--set dt"),
    "--set a string into a subsystem's parameter (its trim block uses it too)": (
        "acs.yaml", ["--set", "roll_omega0=abc"], lambda f: None, "--set roll_omega0"),
    "bad literal inside a subsystem used 3 times": (
        "acs.yaml", [], lambda f: _edit(f, "wheel.yaml", "params: {period_s: $period_s}}",
                                        "params: {period_s: -1.0}}"), "period_s"),
    "a block that is not a mapping": (
        "acs.yaml", [], lambda f: _edit(f, "wheel.yaml", "{type: Rotor, params: {omega0: $omega0}}",
                                        "5"), "a block is a mapping"),
    "blocks that are not a mapping": (
        "acs.yaml", [], lambda f: _set(f, "wheel.yaml", "blocks", [5]),
        "must be a non-empty mapping"),
    "a subsystem cut before blocks:": (
        "acs.yaml", [], lambda f: _cut_before_blocks(f, "wheel.yaml"), "blocks: missing"),
    "an unparsable subsystem": (
        "acs.yaml", [], lambda f: _edit(f, "wheel.yaml", "\noutports:", "\noutports: [\n"),
        "wheel.yaml"),
    "a subsystem file that does not exist": (
        "axis.yaml", [], lambda f: _edit(f, "axis.yaml", "type: wheel.yaml", "type: whel.yaml"),
        "subsystem file not found"),
}
CAUSES.update({f"{rel} cut before blocks:": (rel, [], (lambda r: lambda f: _cut_before_blocks(
    f, r))(rel), "blocks: missing") for rel in FILES})


@pytest.mark.parametrize("cause", sorted(CAUSES))
def test_one_line_per_cause(cause, tmp_path, capsys):
    rel, extra, edit, says = CAUSES[cause]
    folder = str(tmp_path / "d")
    shutil.copytree(DIAGRAM_DIR, folder)
    edit(folder)
    capsys.readouterr()
    code = main(["check", os.path.join(folder, rel), *extra])
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert code == 2 and len(lines) == 1, err
    m = LINE.match(lines[0])
    assert m and m["line"] and os.path.isfile(m["file"]), lines[0]  # file:line, always
    assert says in lines[0], lines[0]
    assert false_followups(err) == []


def test_set_suggests_the_leaf_parameter(capsys):
    assert main(["check", os.path.join(DIAGRAM_DIR, "axis.yaml"), "--set", "pid.kdd=3"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("(did you mean 'pid.kd'?)"), err


# ----- output paths and partial results ----------------------------------------------------
def bad_output_paths(tmp_path) -> list[str]:
    """Places no file can be written, as a user might type them."""
    (tmp_path / "folder").mkdir()
    (tmp_path / "file.txt").write_text("x")
    paths = ["/proc/x.npz", str(tmp_path / "folder"), str(tmp_path / "file.txt" / "r.npz"),
             str(tmp_path / ("n" * 300 + ".npz")), str(tmp_path / "file.txt" / "a" / "b.npz")]
    if os.path.isfile("/etc/hostname"):
        paths.append("/etc/hostname/r.npz")
    if os.geteuid() != 0:  # root writes into read-only folders
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        paths.append(str(ro / "r.npz"))
    return paths


@pytest.mark.parametrize("option", ["--out", "--rerun", "--checkpoint"])
def test_unwritable_output_refused_before_anything_runs(option, tmp_path, capsys, monkeypatch):
    import acsflow.cli as cli

    def never(args):
        raise AssertionError("the diagram was loaded before the output path was checked")

    monkeypatch.setattr(cli, "load_plan", never)
    axis = os.path.join(DIAGRAM_DIR, "axis.yaml")
    for path in bad_output_paths(tmp_path):
        capsys.readouterr()
        code = main(["run", axis, "--duration", "1", "--quiet", option, path])
        err = capsys.readouterr().err.splitlines()
        assert code == 2 and len(err) == 1, (path, err)
        assert err[0].startswith(f"acsflow: error: {option} {path}: "), err[0]


SMALL = """\
schema: 1
blocks:
  c: {type: Constant, params: {value: 2.0}}
  g: {type: Gain, params: {k: 3.0}}
connections: [c.y -> g.u]
simulation: {dt: 0.1, duration: 20.0}
log: {signals: [g.y]}
"""


def test_failed_write_after_the_run_keeps_the_results(tmp_path, capsys, monkeypatch):
    from acsflow.runtime.results import Results

    path = tmp_path / "small.yaml"
    path.write_text(SMALL)
    out = str(tmp_path / "r.npz")
    original = Results.save

    def save(self, where):  # the disk fills up just as the run ends
        if where == out:
            raise OSError(28, "No space left on device")
        original(self, where)

    monkeypatch.setattr(Results, "save", save)
    monkeypatch.chdir(tmp_path)
    code = main(["run", str(path), "--quiet", "--backend", "interpreted", "--out", out])
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and len(err) == 1, err
    kept = re.search(r"the results are kept in (\S+)$", err[0]).group(1)
    assert out in err[0] and "No space left on device" in err[0]
    np.testing.assert_array_equal(Results.load(kept)["g.y"][:, 0], 6.0)


def test_interrupted_run_writes_only_a_partial_file_and_rerun_says_so(tmp_path, capsys,
                                                                      monkeypatch):
    from acsflow.runtime.results import Results
    from acsflow.runtime.streaming import RerunSink

    calls = {"n": 0}
    original = RerunSink.write

    def write(self, results, filled):  # Ctrl-C during the second chunk
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        original(self, results, filled)

    monkeypatch.setattr(RerunSink, "write", write)
    path = tmp_path / "small.yaml"
    path.write_text(SMALL)
    out = tmp_path / "r.npz"
    code = main(["run", str(path), "--quiet", "--backend", "interpreted", "--out", str(out),
                 "--rerun", str(tmp_path / "r.rrd")])
    assert code == 130
    partial = tmp_path / "r.partial.npz"
    assert not out.exists() and partial.exists()
    assert Results.load(str(partial)).meta["partial"] == "interrupted"
    capsys.readouterr()
    assert main(["rerun", str(partial)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "partial results (the run stopped early at t = " in err[0], err
    renamed = tmp_path / "renamed.npz"
    os.rename(partial, renamed)  # renamed by hand: still known to be partial
    assert main(["rerun", str(renamed)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "partial results" in err[0], err
    os.rename(renamed, partial)
    monkeypatch.setattr(RerunSink, "write", original)
    assert main(["run", str(path), "--quiet", "--backend", "interpreted", "--out", str(out)]) == 0
    assert out.exists() and not partial.exists()  # the finished run supersedes it


def test_second_writer_to_one_out_refuses(tmp_path, capsys):
    from acsflow.runtime.outputs import OutputLock

    path = tmp_path / "small.yaml"
    path.write_text(SMALL)
    out = str(tmp_path / "r.npz")
    with OutputLock(out):  # the first run, still running
        code = main(["run", str(path), "--quiet", "--backend", "interpreted", "--out", out])
        err = capsys.readouterr().err.splitlines()
        assert code == 2 and len(err) == 1 and "another run" in err[0], err
        assert not os.path.exists(out)
    assert main(["run", str(path), "--quiet", "--backend", "interpreted", "--out", out]) == 0
    assert os.path.exists(out) and not os.path.exists(tmp_path / ".r.npz.lock")


@pytest.mark.parametrize("seed", range(6))
def test_fuzz_check_subprocess(seed, tmp_path):
    """A handful through a real process: same contract, and a hard timeout."""
    rnd = random.Random(seed)
    folder = str(tmp_path / "d")
    path = make_case(rnd, folder, FILES[seed % len(FILES)])
    env = {k: v for k, v in os.environ.items() if k != "ACSFLOW_DEBUG"}
    proc = subprocess.run([sys.executable, "-m", "acsflow", "check", path], capture_output=True,
                          text=True, env=env, timeout=TIME_BOUND_S + 20, cwd=str(tmp_path))
    assert_contract(proc.returncode, proc.stdout, proc.stderr, path, str(tmp_path))


def test_tag_mutation_is_refused_not_run(tmp_path, capsys, monkeypatch):
    """The worst tag, placed as a value, a key and a document tag: refused, nothing runs."""
    monkeypatch.chdir(tmp_path)
    folder = str(tmp_path / "d")
    shutil.copytree(DIAGRAM_DIR, folder)
    for rel in FILES:
        path = os.path.join(folder, rel)
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        for variant in (re.sub(r"^schema: 1", f"schema: {TAGS[0]}", text, flags=re.M),
                        f"--- {TAGS[0]}\n" + text, f"? {TAGS[0]}\n: 1\n" + text):
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(variant)
            code, out, err = check_in_process(capsys, path)
            assert code == 2
            assert_contract(code, out, err, path, str(tmp_path))
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)


# ----- the surfaces of issue 26: imports, own blocks, scenario files, quantities, output
# paths onto inputs, disk full ---------------------------------------------------------------
NEW_SURFACE_MUTANTS = 24  # per surface (6 surfaces): seeded, counted like the diagrams above
OWN_BODIES = ["return (p.k * u.u,)", "return (u.u, 1.0)", "return ()", "return None", "pass",
              "return p.k * u.u", "return ([1.0, 2.0],)", "return ('text',)", "return (u.v,)",
              "return (1.0 / u.u,)", "raise RuntimeError('boom')", "return (undefined,)",
              "return ({'a': 1},)", "import numpy as np\nreturn (np.ones((2, 2)),)",
              "if t > 0.5:\n    raise ValueError('late')\nreturn (u.u,)"]
OWN_OUTPUTS = ['Out("y")', 'Out("y", depends_on=())', 'Out("y"), Out("z")',
               'Out("y", shape=(2,))']
MODULES = {
    "good.py": own_module("Mine", "return (p.k * u.u,)"),
    "syntax.py": "def f(:\n", "raises.py": "raise RuntimeError('at import')\n",
    "noblocks.py": "x = 1\n", "badblocks.py": "BLOCKS = (1, 'a')\n",
    "notpy.txt": "BLOCKS = ()\n",
}
SMALL_OWN = """\
schema: 1
diagram: own
imports: {imports}
parameters: {{omega0: 25.0}}
blocks:
  src: {{type: Constant, params: {{value: $omega0}}}}
  mine: {{type: Mine}}
connections: [src.y -> mine.u]
simulation: {{dt: 0.01, duration: 1.0}}
log: {{every: 0.1, signals: [mine.y]}}
"""
QUANTITIES = ["5 V", "250 furlongs", "250 rpm", "20 rad/s", "1e400 rpm", "nan rad/s",
              "-3 deg", "3 m/s**2", "abc", "[1, 2]", "", "2 V/rad", "0x10 rad/s", "1 1"]


def _outside_marker_module(folder: str) -> str:
    """A module outside ``folder`` whose import would leave a marker (must never run)."""
    outside = os.path.dirname(folder)
    path = os.path.join(outside, "outside_mod.py")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(f"open({os.path.join(outside, MARKER)!r}, 'w').close()\nBLOCKS = ()\n")
    return path


def _case_imports(rnd, folder):
    for name, text in MODULES.items():
        with open(os.path.join(folder, name), "w", encoding="utf-8") as fh:
            fh.write(text)
    _outside_marker_module(folder)
    pool = [*MODULES, "../outside_mod.py", "missing.py", "os", "no.such.module", "d.yaml",
            "/etc/passwd", "sub/../good.py", "", 5, None, [1], {"a": 1}, "good"]
    imports = rnd.choice([rnd.sample(pool, rnd.randint(1, 3)), rnd.choice(pool)])
    path = os.path.join(folder, "d.yaml")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(SMALL_OWN.format(imports=json_flow(imports)))
    return ["check", path]


def json_flow(value) -> str:
    import json

    return json.dumps(value)


def _case_own_block(rnd, folder):
    body, outputs = rnd.choice(OWN_BODIES), rnd.choice(OWN_OUTPUTS)
    with open(os.path.join(folder, "mine.py"), "w", encoding="utf-8") as fh:
        fh.write(own_module("Mine", body, outputs))
    path = os.path.join(folder, "d.yaml")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(SMALL_OWN.format(imports="[mine.py]"))
    if rnd.random() < 0.5:
        return ["check", path]
    return ["run", path, "--quiet", "--backend", "interpreted", "--out",
            os.path.join(folder, "r.npz")]


def _case_quantity(rnd, folder):
    shutil.copytree(DIAGRAM_DIR, os.path.join(folder, "d"))
    path = os.path.join(folder, "d", "axis.yaml")
    option = rnd.choice(["--set", "--set", "--batch", "--grid"])
    key = rnd.choice(["omega0", "setpoint_deg", "inertia", "wheel/rotor.omega0", "kd", "dt"])
    value = rnd.choice(QUANTITIES)
    if option == "--set":
        return ["check", path, "--set", f"{key}={value}"]
    items = [rnd.choice(QUANTITIES + ["20", "25"]) for _ in range(rnd.randint(1, 3))]
    return ["check", path, option, f"{key}={','.join(items)}"]


def _case_output_onto_input(rnd, folder):
    shutil.copytree(DIAGRAM_DIR, os.path.join(folder, "d"))
    top = os.path.join(folder, "d", "axis.yaml")
    targets = [top, os.path.join(folder, "d", "wheel.yaml"),
               os.path.join(folder, "d", ".", "wheel.yaml"),
               os.path.join(folder, "d", "fdi", "..", "axis.yaml")]
    link = os.path.join(folder, "link.npz")
    os.symlink(top, link)
    targets.append(link)
    option = rnd.choice(["--out", "--rerun", "--checkpoint"])
    return ["run", top, "--quiet", "--duration", "1", option, rnd.choice(targets)]


def _case_scenario_file(rnd, folder):
    src = os.path.join(DIAGRAM_DIR, "scenarios", "mixed.yaml")
    path = os.path.join(folder, "s.yaml")
    with open(src, encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    for _ in range(rnd.choice([1, 2, 3])):
        mutate_data(rnd, data, "s.yaml")
    text = dump(data)
    if rnd.random() < 0.3:
        text = mutate_text(rnd, text)
    with open(path, "w", encoding="utf-8", errors="surrogatepass") as fh:
        fh.write(text)
    return ["scenario-file", path]


def _case_disk_full(rnd, folder, monkeypatch):
    """A write that fails as on a full disk, at one of the places a run writes."""
    from acsflow.runtime import checkpoint as ck_module
    from acsflow.runtime import outputs
    from acsflow.runtime.results import Results

    path = os.path.join(folder, "small.yaml")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(SMALL)
    where = rnd.choice(["results", "results-and-fallback", "checkpoint", "lock"])

    if where == "results":
        original = Results.save
        monkeypatch.setattr(Results, "save", lambda self, p, **k: enospc() if p.startswith(
            folder) else original(self, p, **k))
    elif where == "results-and-fallback":
        monkeypatch.setattr(Results, "save", lambda self, p, **k: enospc())
    elif where == "checkpoint":
        monkeypatch.setattr(ck_module, "atomic_write", enospc)
    else:
        monkeypatch.setattr(outputs, "open", FullFile, raising=False)
    return ["run", path, "--quiet", "--backend", "interpreted", "--out",
            os.path.join(folder, "r.npz"), "--checkpoint", os.path.join(folder, "r.ckpt"),
            "--checkpoint-every", "0"]


RUN_LINE = re.compile(r"^(acsflow: error: \S.*|partial results up to the failure written to "
                      r"\S+|done: .*|acsflow: warning: .*)$")


def assert_new_contract(code, out, err, argv, folder):
    """exit 0 or 2 (a run may end 2 after keeping its results); stderr lines of the form
    ``acsflow: error: ...`` naming no Python exception; nothing imported from outside."""
    context = f"\n--- argv {argv}\n--- stderr\n{err}"
    assert not os.path.exists(os.path.join(os.path.dirname(folder), MARKER)), \
        "a module outside the diagram's folder ran" + context
    assert "Traceback" not in err + out, context
    assert code in (0, 2), f"exit {code}" + context
    for line in err.splitlines():
        assert RUN_LINE.match(line), f"malformed line {line!r}" + context
        msg = line.partition(": error: ")[2]
        generic = GENERIC.search(msg)
        allowed = re.search(r"raised \w+|\w+ while importing|(ValueError|RuntimeError|"
                            r"AttributeError|NameError|TypeError|ZeroDivisionError)( at|:)", msg)
        assert not generic or allowed, f"unvalidated input: {line!r}" + context
    if code == 2 and err:
        assert "acsflow: error: " in err, context


def _run_one(capsys, argv):
    capsys.readouterr()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, TIME_BOUND_S * 3)
    try:
        if argv[0] == "scenario-file":
            from acsflow.fdi.scenarios import files as scenario_files
            from acsflow.runtime.errors import DiagramError

            try:
                scenario_files.load(argv[1])
                code, err = 0, ""
            except DiagramError as exc:
                code, err = 2, "".join(f"acsflow: error: {ln}\n" for ln in str(exc).splitlines())
            out = ""
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                code = main(argv)
            out, err = capsys.readouterr()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    return code, out, err


def test_fuzz_new_surfaces(capsys, tmp_path, monkeypatch):
    """NEW_SURFACE_MUTANTS seeded mutants on each surface of issue 26; counted: tracebacks
    (a broken contract), hangs, false follow-up lines; per surface the exits. Output paths
    onto inputs must leave the input unchanged; a disk-full run must keep its results (the
    final file, a fallback named in the line, or a line saying how much they need) and
    leave no lock or temporary file."""
    surfaces = {"imports": _case_imports, "own blocks": _case_own_block,
                "quantities": _case_quantity, "outputs onto inputs": _case_output_onto_input,
                "scenario files": _case_scenario_file, "disk full": None}
    counts = {"mutants": 0, "tracebacks": 0, "hangs": 0, "false_followups": 0}
    exits: dict[str, dict[int, int]] = {s: {} for s in surfaces}
    problems = []
    for s_i, (surface, make) in enumerate(surfaces.items()):
        for seed in range(NEW_SURFACE_MUTANTS):
            rnd = random.Random(50_000 + 1000 * s_i + seed)
            folder = str(tmp_path / f"s{s_i}" / f"m{seed}")
            os.makedirs(folder)
            monkeypatch.chdir(folder)
            with monkeypatch.context() as m:
                argv = (_case_disk_full(rnd, folder, m) if make is None
                        else make(rnd, folder))
                inputs = {p: open(p, "rb").read() for p in argv[1:] if isinstance(p, str)
                          and os.path.isfile(p) and p.endswith((".yaml", ".npz"))}

                def check(code, out, err, argv=argv, folder=folder, inputs=inputs,
                          surface=surface):
                    assert_new_contract(code, out, err, argv, folder)
                    for p, before in inputs.items():
                        with open(p, "rb") as fh:
                            assert fh.read() == before, f"{p} changed"
                    if surface == "outputs onto inputs":
                        assert code == 2 and len(err.splitlines()) == 1 and \
                            "this command reads" in err, err
                    if surface == "disk full":
                        _assert_kept(code, err, folder)

                done = count_one(counts, problems, f"{surface} {seed}",
                                 lambda argv=argv: _run_one(capsys, argv), check)
            if done is not None:
                exits[surface][done[0]] = exits[surface].get(done[0], 0) + 1
    print(f"fuzz new surfaces: {counts}; exits by surface: {exits}")
    assert counts["tracebacks"] == counts["hangs"] == counts["false_followups"] == 0, \
        (counts, problems[:5])
    for surface, by_code in exits.items():  # each surface reaches its refusals
        assert by_code.get(2, 0) > 0, (surface, by_code)


def _assert_kept(code, err, folder):
    from acsflow.runtime.results import Results

    left = [n for n in os.listdir(folder) if n.startswith(".") or ".tmp" in n]
    assert left == [], f"left behind: {left}"
    final = os.path.join(folder, "r.npz")
    if os.path.exists(final):
        assert Results.load(final)["g.y"].shape == (201, 1)
        return
    kept = re.search(r"the results are kept in (\S+)$", err, re.M)
    if kept:
        assert Results.load(kept.group(1))["g.y"].shape == (201, 1)
        os.unlink(kept.group(1))
        return
    assert code == 2 and ("they need about" in err or "cannot write there" in err), err
