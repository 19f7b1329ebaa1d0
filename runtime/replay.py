"""Replay: a subsystem diagram file run on recorded signals.

Each inport of the file is played by a FromRecords block (blocks/playback.py) from a
(T, B) or (T, B, n) array of samples every ``period`` s (row k at t = k·period, the
layout a Result logs), B scenarios, at the subsystem's own step: a detector of
diagrams/fdi/detectors/ runs on a closed-loop run's logged telemetry at its 6-s rate
(3000 min: 30,000 ticks), bit for bit what it gives in the loop. ``acsflow.api.replay``
is the same with the full registry.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile

import numpy as np

from acsflow.runtime.results import Results

REPLAYED = "sub"
"""The replayed subsystem's block name in the wrapper diagram (its keys lose the prefix)."""


def file_dt(data: dict) -> float | None:
    """The numeric ``simulation.dt`` of a parsed diagram file (a ``$name`` read from its
    parameters), or None."""
    dt = (data.get("simulation") or {}).get("dt")
    if isinstance(dt, str) and dt.startswith("$"):
        dt = (data.get("parameters") or {}).get(dt[1:])
    return float(dt) if isinstance(dt, int | float) and not isinstance(dt, bool) else None


def override_key(key: str) -> str:
    """A key of the subsystem (``curves``, ``decision.curves``, ``observer.model``) as the
    wrapper's override key."""
    return f"{REPLAYED}/{key}" if "." in key else f"{REPLAYED}.{key}"


def _targets(spec) -> list:
    to = spec.get("to", []) if isinstance(spec, dict) else spec
    return to if isinstance(to, list) else [to]


def _records(path: str, ports: dict, inputs: dict, batch: dict) -> dict[str, np.ndarray]:
    """The inputs of inports read inside, as float64 arrays, checked (ValueError, one line)."""
    unknown = sorted(set(inputs) - set(ports))
    if unknown:
        raise ValueError(f"replay: {path} has no inport {unknown[0]!r} (inports: "
                         f"{', '.join(map(str, ports))})")
    read = {p: np.asarray(v, dtype=np.float64) for p, v in inputs.items() if _targets(ports[p])}
    if not read:
        raise ValueError(f"replay: no records for an inport of {path} that is read")
    shapes = {p: a.shape for p, a in read.items()}
    bad = next((p for p, s in shapes.items() if len(s) not in (2, 3)), None)
    if bad is not None:
        raise ValueError(f"replay: inputs[{bad!r}] must be (T, B) or (T, B, n), got shape "
                         f"{shapes[bad]}")
    t_len, n_batch = shapes[next(iter(shapes))][:2]
    odd = next((p for p, s in shapes.items() if s[:2] != (t_len, n_batch)), None)
    if odd is not None:
        raise ValueError(f"replay: inputs[{odd!r}] has shape {shapes[odd]}, the others "
                         f"(T, B) = ({t_len}, {n_batch})")
    if t_len < 2 or n_batch < 1:
        raise ValueError(f"replay: need at least 2 samples and 1 scenario, got (T, B) = "
                         f"({t_len}, {n_batch})")
    for key, values in batch.items():
        if len(values) != n_batch:
            raise ValueError(f"replay: batch[{key!r}] has {len(values)} values for "
                             f"{n_batch} scenarios")
    return read


def wrapper(path: str, data: dict, read: dict, t_len: int, period: float, dt: float,
            log=()) -> dict:
    """The diagram that plays ``read`` into the subsystem file ``path`` (parsed ``data``):
    FromRecords ``in_<port>`` (records from parameter ``rec_<port>``) or, for an inport
    read inside but not given, a Constant of its file ``value``; logs every outport."""
    blocks, wires = {REPLAYED: {"type": path}}, []
    for port, spec in (data.get("inports") or {}).items():
        if not _targets(spec):
            continue
        if port in read:
            blocks[f"in_{port}"] = {"type": "FromRecords",
                                    "params": {"records": f"$rec_{port}", "period_s": period}}
        else:
            value = spec.get("value", 0.0) if isinstance(spec, dict) else 0.0
            if isinstance(value, str):
                raise ValueError(f"replay: no records for inport {port!r} of {path}")
            blocks[f"in_{port}"] = {"type": "Constant", "params": {"value": value}}
        wires.append(f"in_{port}.y -> {REPLAYED}.{port}")
    signals = [f"{REPLAYED}.{o}" for o in data["outports"]] + [f"{REPLAYED}/{s}" for s in log]
    sim = data.get("simulation") or {}
    integrator = sim.get("integrator", "euler")
    return {
        "schema": 1, "diagram": f"replay_{data.get('diagram', 'subsystem')}",
        "parameters": {f"rec_{p}": 0.0 for p in read}, "blocks": blocks, "connections": wires,
        "simulation": {"dt": float(dt), "duration": (t_len - 1) * period,
                       "integrator": integrator if isinstance(integrator, str) else "euler",
                       "seed": 0},
        "log": {"every": period, "signals": signals},
    }


def replay(path: str, inputs: dict, registry: dict, period: float | None = None,
           dt: float | None = None, sets: dict | None = None, batch: dict | None = None,
           log=(), backend: str = "compiled", progress: bool = False) -> Results:
    """Run the subsystem file ``path`` on recorded ``inputs`` (inport -> (T, B[, n])).

    It runs at the file's own step ``dt`` (default its ``simulation.dt``; ``period``, the
    records' sample period, defaults to dt) for (T − 1)·period s with the file's
    integrator, and logs every ``period``: T samples. Inports nothing reads inside may be
    given or not (a detector's unused ``command``); the others need records, or play their
    file ``value``. ``sets``: the subsystem's parameters for every scenario (its own names,
    as --set on the file: ``curves``, ``decision.curves``, ``observer.model``; file paths
    relative to the working directory); ``batch``: per-scenario values (lists of B).
    Result keys: the outports' names, plus ``log``'s signals inside it
    (``decision/cusum.statistic``). ValueError, one line, for bad inputs; DiagramError as
    any diagram's (records too short for the run included)."""
    from acsflow.runtime.scheduler import RunOptions
    from acsflow.runtime.simulator import Simulator, Source
    from acsflow.runtime.yamlfile import load_yaml

    path = os.path.abspath(path)
    data = load_yaml(path)
    ports = data.get("inports") or {}
    if not isinstance(ports, dict) or not ports or not data.get("outports"):
        raise ValueError(f"replay: {path} has no inports or no outports to replay")
    batch = batch or {}
    read = _records(path, ports, inputs, batch)
    t_len, n_batch = next(iter(read.values())).shape[:2]
    dt = dt if dt is not None else file_dt(data)
    if dt is None:
        raise ValueError(f"replay: {path} sets no numeric simulation.dt: give dt")
    period = dt if period is None else float(period)
    spec = wrapper(path, data, read, t_len, period, dt, log)
    common = {override_key(k): v for k, v in (sets or {}).items()}
    scenarios = [{**common, **{f"rec_{p}": a[:, b] for p, a in read.items()},
                  **{override_key(k): v[b] for k, v in batch.items()}}
                 for b in range(n_batch)]
    folder = tempfile.mkdtemp(prefix="acsflow-replay-")
    try:
        wrapper_path = os.path.join(folder, "replay.yaml")
        with open(wrapper_path, "w") as fh:
            json.dump(spec, fh)  # JSON is YAML
        results = Simulator(Source(wrapper_path, registry, scenarios), backend,
                            RunOptions(progress=progress)).run()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    cut = len(REPLAYED) + 1
    return Results(results.time, {k[cut:]: v for k, v in results.signals.items()},
                   {k[cut:]: v for k, v in results.units.items()}, dict(results.meta))
