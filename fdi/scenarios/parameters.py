"""Scenarios (fdi/vocabulary.py) as diagram parameters: one conversion per diagram family.

* :func:`one_axis`: one wheel and body axis, diagrams/fdi/axis.yaml and envelope_axis.yaml
  (the axis's inertia and K_d from fdi/plant.py);
* :func:`acs`: the three-axis ACS, diagrams/acs.yaml (``prefix=""``) or a diagram with it
  as its ``acs`` block (fdi/three_axis.yaml, fdi/campaign.yaml, arrays/pyramid4_fdi.yaml:
  ``prefix="acs."``), per body axis its setpoint schedule, per wheel (the axes' own, or an
  array's w1..wN) its start and fault rows; bearing temperatures at the top level.

A field that is None is not written (the diagram's own value). A fault never removed, and
every padding row or change, gets :func:`~acsflow.fdi.vocabulary.never_min` of the run's
end (``end_min``): the one place a number stands for "never". :func:`batch` pads a batch's
schedules and fault lists to equal shapes.
"""

from __future__ import annotations

from acsflow.fdi.plant import AXES, INERTIA, kd
from acsflow.fdi.scenarios.envelope import NOMINAL_SIGMA
from acsflow.fdi.vocabulary import KINDS, LOSS, NOMINAL, Conditions, Fault, Scenario, never_min
from acsflow.runtime.yamlfile import load_yaml


def diagram_minutes(diagram: str) -> float:
    """The record length of ``diagram``'s own ``simulation.duration`` [min]."""
    return float(load_yaml(diagram)["simulation"]["duration"]) / 60.0


def fault_rows(sc: Scenario, wheel: str, kind: str, end_min: float, rows: int = 0) -> list:
    """FaultSchedule rows [onset_min, removal_min, value] of ``kind`` on ``wheel`` (a loss:
    V_bus 0), padded to ``rows`` with rows that never act (nominal value)."""
    never = never_min(end_min)
    out = [[f.onset_min, never if f.removal_min is None else f.removal_min,
            0.0 if f.kind == LOSS else f.value] for f in sc.faults_on(wheel, kind)]
    if len(out) > rows > 0:
        raise ValueError(f"{wheel}: {len(out)} {kind} faults, more than {rows}")
    return out + [[never, never, NOMINAL[kind]] for _ in range(rows - len(out))]


def schedule(c: Conditions, end_min: float, changes: int | None = None) -> tuple[list, list]:
    """The setpoint changes (times [min], angles [deg]) of ``c``, padded to ``changes``
    with changes after the run's end that repeat the last setpoint."""
    times, angles = list(c.changes_min), list(c.changes_deg)
    pad = 0 if changes is None else changes - len(times)
    if pad < 0:
        raise ValueError(f"{c.axis}: {len(times)} setpoint changes, more than {changes}")
    last = angles[-1] if angles else c.setpoint_deg
    never = never_min(end_min)
    return times + [never + k for k in range(pad)], angles + [last] * pad


def faults_of(params: dict, wheels, end_min: float, prefix: str = "") -> list[Fault]:
    """The faults a diagram's fault-row parameters (``{prefix}{wheel}_{kind}_faults``)
    apply in a run of ``end_min`` minutes: the inverse of :func:`fault_rows` (a removal
    after the run's end: never removed)."""
    out = []
    for w in wheels:
        for kind in KINDS:
            for on, off, value in params.get(f"{prefix}{w}_{kind}_faults", []):
                out.append(Fault(w, kind, float(value), float(on),
                                 None if off > end_min else float(off)))
    return out


def _rows_of(rows, wheel: str, kind: str) -> int:
    return rows.get((wheel, kind), 0) if isinstance(rows, dict) else int(rows or 0)


def _put(out: dict, key: str, value) -> None:
    if value is not None:
        out[key] = value


def one_axis(sc: Scenario, end_min: float, changes: int | None = None, rows=None) -> dict:
    """Parameters of a one-axis diagram (fdi/axis.yaml, fdi/envelope_axis.yaml) for the
    scenario's one axis; ``changes``/``rows``: padding (:func:`batch`)."""
    (c,) = sc.axes
    out = {"inertia": INERTIA[c.axis], "kd": kd(c.axis)}
    _put(out, "setpoint_deg", c.setpoint_deg)
    if c.changes_min is not None:
        out["changes_min"], out["changes_deg"] = schedule(c, end_min, changes)
    _put(out, "omega0", c.omega0)
    _put(out, "temperature_c", c.temperature_c)
    _put(out, "disturbance_bias", c.bias)
    _put(out, "disturbance_amplitude", c.amplitude)
    _put(out, "disturbance_phase", c.phase)
    _put(out, "disturbance_sigma", None if c.sigma_factor is None
         else c.sigma_factor * NOMINAL_SIGMA)
    _put(out, "momentum_dump", c.momentum_dump)
    for kind in KINDS:
        out[f"{kind}_faults"] = fault_rows(sc, c.axis, kind, end_min, _rows_of(rows, None, kind))
    _put(out, "seed", sc.seed)
    if sc.ripple_scale != 1.0:
        out["axis/wheel.ripple_scale"] = float(sc.ripple_scale)
    return out


def acs(sc: Scenario, end_min: float, prefix: str = "", changes: int | None = None,
        rows=None) -> dict:
    """Parameters of the three-axis ACS (acs.yaml's own names after ``prefix``): per body
    axis its setpoint schedule, per wheel (``sc.wheels``, else the axes') its initial speed,
    fault rows and (top level) bearing temperature, the disturbance vectors and momentum
    dumping when the scenario sets them, the noise seed."""
    if sorted(c.axis for c in sc.axes) != sorted(AXES):
        raise ValueError(f"need one axis each of {AXES}, got {[c.axis for c in sc.axes]}")
    out: dict = {}
    _put(out, "seed", sc.seed)
    axes = sorted(sc.axes, key=lambda c: AXES.index(c.axis))
    for c in axes:
        _put(out, f"{prefix}{c.axis}_setpoint_deg", c.setpoint_deg)
        if c.changes_min is not None:
            times, angles = schedule(c, end_min, changes)
            out[f"{prefix}{c.axis}_changes_min"], out[f"{prefix}{c.axis}_changes_deg"] = \
                times, angles
    for w in sc.wheels or axes:
        _put(out, f"{prefix}{w.axis}_omega0", w.omega0)
        _put(out, f"{w.axis}_temperature_c", w.temperature_c)
        for kind in KINDS:
            out[f"{prefix}{w.axis}_{kind}_faults"] = fault_rows(
                sc, w.axis, kind, end_min, _rows_of(rows, w.axis, kind))
    dumps = [c.momentum_dump for c in axes if c.momentum_dump is not None]
    if dumps:
        out[f"{prefix}momentum_dump"] = all(dumps)
    if all(c.bias is not None for c in axes):
        out[f"{prefix}disturbance_bias"] = [c.bias for c in axes]
        out[f"{prefix}disturbance_amplitude"] = [c.amplitude for c in axes]
        out[f"{prefix}disturbance_phase"] = [c.phase for c in axes]
        out[f"{prefix}disturbance_sigma"] = [c.sigma_factor * NOMINAL_SIGMA for c in axes]
    return out


def batch(scenarios, convert, end_min: float, rows=None, **kwargs) -> list[dict]:
    """``convert`` (:func:`one_axis`, :func:`acs`) of every scenario, its setpoint schedules
    padded to the batch's longest and every wheel's fault list of a kind to the batch's
    longest (``rows``: to that many): a batched run needs equal shapes."""
    changes = max((len(c.changes_min) for s in scenarios for c in s.axes
                   if c.changes_min is not None), default=None)
    if rows is None:
        rows = {}
        for s in scenarios:
            for w in s.wheels or s.axes:
                for kind in KINDS:
                    n = len(s.faults_on(w.axis, kind))
                    for key in ((w.axis, kind), (None, kind)):  # per wheel; one-axis: per kind
                        rows[key] = max(rows.get(key, 0), n)
    return [convert(s, end_min, changes=changes, rows=rows, **kwargs) for s in scenarios]
