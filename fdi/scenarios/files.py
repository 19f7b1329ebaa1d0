"""Scenario files: any number of three-axis FDI scenarios, run as one batch.

A scenario file (diagrams/scenarios/*.yaml) is data only::

    schema: 1
    duration_min: 600              # every scenario of the file (one batch)
    scenarios:
      - name: roll_bus_drop         # letters, digits, _
        setpoints:                  # per axis: [[t_min, deg], ...], the first at t = 0
          roll: [[0, 3.0], [300, 5.0]]
        wheels:                     # per axis: initial speed [rad/s], bearing temperature [degC]
          roll: {omega0: 22.0, temperature_c: 30.0}
        faults:                     # per axis: any number, lists of any length
          roll: [{kind: vbus, onset_min: 100, removal_min: 200, value: 4.0}]
        seed: 3                     # noise seed (default 1)

An axis not given holds 0 deg, starts at 25 rad/s and 23 degC and stays healthy. Each
entry becomes a :class:`~acsflow.fdi.vocabulary.Scenario` (its parameters of
diagrams/fdi/three_axis.yaml: fdi/scenarios/parameters.py ``acs``), its faults the truth the
declarations are scored against (fdi/decision/scoring.py). A bad entry is one
DiagramError line naming the file, line and key.

**Wheel arrays.** ``array: pyramid4`` (a name of ARRAYS) or ``array: FILE.yaml`` (a diagram
like diagrams/arrays/pyramid4_fdi.yaml: an ``acs`` block of acs_array*.yaml with its
``axes``, a detector slot per wheel; the path relative to the scenario file) runs the
scenarios on that array: ``setpoints`` stay per body axis (roll, pitch, yaw), ``wheels``
and ``faults`` are per wheel, w1..wN (N the columns of ``axes``), and a fault may be a
total loss, ``{kind: loss, onset_min: 30}``: V_bus 0 from then on, never removed::

    schema: 1
    array: pyramid4
    duration_min: 120
    scenarios:
      - name: w2_lost
        setpoints: {yaw: [[0, 5.0], [60, -5.0]]}
        faults: {w2: [{kind: loss, onset_min: 30}]}
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

from acsflow.fdi.plant import AXES
from acsflow.fdi.vocabulary import KINDS, LOSS, Conditions, Fault, Scenario
from acsflow.runtime.errors import DiagramError, ErrorCollector, Where
from acsflow.runtime.manifest import REPO
from acsflow.runtime.yamlfile import line_of, load_yaml

ARRAYS = {"pyramid4": os.path.join(REPO, "diagrams", "arrays", "pyramid4_fdi.yaml")}
"""The named arrays a scenario file may run on (``array:``)."""
TOP = ("schema", "description", "duration_min", "array", "scenarios")
ENTRY = ("name", "setpoints", "wheels", "faults", "seed")
WHEEL = {"omega0": 25.0, "temperature_c": 23.0}
FAULT = ("kind", "onset_min", "removal_min", "value")
NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class ScenarioFile:
    """``array``: the array diagram the scenarios run on (None: three_axis.yaml), with its
    ``wheels`` (the three axes without an array)."""

    path: str
    duration_min: float
    scenarios: tuple
    array: str | None = None
    wheels: tuple = AXES


def array_wheels(diagram: str) -> tuple[str, ...] | None:
    """w1..wN of an array diagram (N: the columns of its ``acs`` block's ``axes``); None
    when the file is not one."""
    try:
        axes = load_yaml(diagram)["blocks"]["acs"]["params"]["axes"]
        n = len(axes[0])
    except (OSError, KeyError, TypeError, IndexError, ValueError, DiagramError):
        return None
    return tuple(f"w{i + 1}" for i in range(n)) if n >= 3 else None


def _number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and v == v and abs(v) < 1e300


def load(path: str) -> ScenarioFile:
    """Read and check a scenario file; DiagramError with every problem (file, line, key)."""
    data = load_yaml(path)
    errors = ErrorCollector()

    def bad(container, key, where_key: str, msg: str):
        errors.add(Where(path, line_of(container, key), where_key), msg)

    if not isinstance(data, dict):
        raise DiagramError([(Where(path, 1, ""), "a scenario file is a mapping of keys")])
    for key in data:
        if key not in TOP:
            bad(data, key, str(key), f"unknown key (keys: {', '.join(TOP)})")
    if data.get("schema") != 1:
        bad(data, "schema", "schema", f"schema must be 1, got {data.get('schema')!r}")
    duration = data.get("duration_min")
    if not (_number(duration) and duration > 0):
        bad(data, "duration_min", "duration_min", f"must be a number > 0 (min), got {duration!r}")
    array, wheels = None, AXES
    if "array" in data:
        name = data["array"]
        array = ARRAYS.get(name) if isinstance(name, str) else None
        if array is None and isinstance(name, str) and name.endswith((".yaml", ".yml")):
            array = os.path.join(os.path.dirname(os.path.abspath(path)), name)
        found = array_wheels(array) if array else None
        if found is None:
            bad(data, "array", "array", f"an array name ({', '.join(ARRAYS)}) or an array "
                                        f"diagram file with an acs block's axes, got {name!r}")
            array = None
        else:
            wheels = found
    entries = data.get("scenarios")
    if not isinstance(entries, list) or not entries:
        bad(data, "scenarios", "scenarios", "must be a non-empty list of scenarios")
        entries = []
    out, names = [], set()
    for i, entry in enumerate(entries):
        here = f"scenarios[{i}]"
        if not isinstance(entry, dict):
            bad(entries, i, here, "a scenario is a mapping (name, setpoints, wheels, faults)")
            continue
        for key in entry:
            if key not in ENTRY:
                bad(entry, key, f"{here}.{key}", f"unknown key (keys: {', '.join(ENTRY)})")
        name = entry.get("name")
        if not (isinstance(name, str) and NAME.match(name)) or name in names:
            bad(entry, "name", f"{here}.name", f"a unique name of letters, digits and _, got "
                                               f"{name!r}")
        names.add(name)
        seed, faults, axes, wheel_starts = entry.get("seed", 1), [], [], []
        if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
            bad(entry, "seed", f"{here}.seed", f"an integer >= 0, got {seed!r}")
        for section in ("setpoints", "wheels", "faults"):
            table = entry.get(section, {}) or {}
            if not isinstance(table, dict):
                bad(entry, section, f"{here}.{section}", "a mapping of axis (roll, pitch, "
                                                         "yaw) to its entries")
                continue
            allowed = AXES if section == "setpoints" else wheels
            for axis in table:
                if axis not in allowed:
                    bad(table, axis, f"{here}.{section}.{axis}",
                        f"unknown {'axis' if allowed is AXES else 'wheel'} (of "
                        f"{', '.join(allowed)})")
        tables = {s: entry.get(s) if isinstance(entry.get(s), dict) else {}
                  for s in ("setpoints", "wheels", "faults")}
        for axis in AXES:
            sched = tables["setpoints"].get(axis, [[0, 0.0]])
            key = f"{here}.setpoints.{axis}"
            rows = sched if isinstance(sched, list) else []
            ok = bool(rows) and all(isinstance(r, list) and len(r) == 2
                                    and all(map(_number, r)) for r in rows)
            if ok and (rows[0][0] != 0 or any(b[0] <= a[0] for a, b in zip(rows, rows[1:],
                                                                              strict=False))):
                ok = False
            if not ok:
                bad(tables["setpoints"], axis, key, "a list of [t_min, deg], the first at "
                                                    "t = 0, times increasing")
                rows = [[0, 0.0]]
            axes.append(Conditions(axis, setpoint_deg=float(rows[0][1]),
                                   changes_min=tuple(float(r[0]) for r in rows[1:]),
                                   changes_deg=tuple(float(r[1]) for r in rows[1:])))
        for axis in wheels:
            wheel = tables["wheels"].get(axis, {}) or {}
            key = f"{here}.wheels.{axis}"
            if not isinstance(wheel, dict):
                bad(tables["wheels"], axis, key, "a mapping with omega0, temperature_c")
                wheel = {}
            for k in wheel:
                if k not in WHEEL or not _number(wheel[k]):
                    bad(wheel, k, f"{key}.{k}", f"one of {', '.join(WHEEL)}, a number")
            values = {k: float(wheel.get(k, v)) if _number(wheel.get(k, v)) else v
                      for k, v in WHEEL.items()}
            wheel_starts.append(Conditions(axis, omega0=values["omega0"],
                                           temperature_c=values["temperature_c"]))
            listed = tables["faults"].get(axis, []) or []
            if not isinstance(listed, list):
                bad(tables["faults"], axis, f"{here}.faults.{axis}", "a list of faults")
                listed = []
            for j, f in enumerate(listed):
                key = f"{here}.faults.{axis}[{j}]"
                problem = _fault_problem(f, array is not None)
                if problem:
                    bad(listed, j, key, problem)
                    continue
                if f["kind"] == LOSS:
                    faults.append(Fault(axis, LOSS, 0.0, float(f["onset_min"])))
                else:
                    faults.append(Fault(axis, f["kind"], float(f["value"]),
                                        float(f["onset_min"]), float(f["removal_min"])))
        faults.sort(key=lambda f: (f.onset_min, wheels.index(f.axis)))
        if array is None:  # the axes' own wheels
            axes = [Conditions(a.axis, a.setpoint_deg, a.changes_min, a.changes_deg, w.omega0,
                               w.temperature_c) for a, w in zip(axes, wheel_starts, strict=True)]
            wheel_starts = []
        out.append(Scenario(tuple(axes), tuple(faults), seed, float(duration or 0),
                            str(name), tuple(wheel_starts)))
    errors.raise_if_any()
    return ScenarioFile(path, float(duration), tuple(out), array, wheels)


def _fault_problem(f, array: bool = False) -> str | None:
    if array and isinstance(f, dict) and f.get("kind") == LOSS:
        if set(f) != {"kind", "onset_min"} or not (_number(f["onset_min"])
                                                   and f["onset_min"] >= 0):
            return "a loss is a mapping with exactly kind and onset_min (>= 0)"
        return None
    if not array and isinstance(f, dict) and f.get("kind") == LOSS:
        return "kind loss (a total wheel loss) needs a wheel array (array: pyramid4)"
    if not isinstance(f, dict) or set(f) != set(FAULT):
        return f"a fault is a mapping with exactly {', '.join(FAULT)}"
    if f["kind"] not in KINDS:
        kinds = (*KINDS, LOSS) if array else KINDS
        return f"kind must be one of {', '.join(kinds)}, got {f['kind']!r}"
    if not all(_number(f[k]) for k in FAULT[1:]):
        return "onset_min, removal_min and value must be numbers"
    if not 0 <= f["onset_min"] < f["removal_min"]:
        return "needs 0 <= onset_min < removal_min"
    if f["value"] < 0:
        return "value (V_bus in V, current limit in A) must be >= 0"
    return None
