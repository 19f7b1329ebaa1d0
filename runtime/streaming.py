"""Rerun streaming as a sink: columnar chunks on the ``sim_time`` timeline.

Entity paths mirror the diagram: ``/<diagram>/<block path>/<port>`` (``/axis/wheel/speed``
for the logged ``wheel.speed``, ``/axis/wheel/rotor/speed`` for ``wheel/rotor.speed``). When
the batch has several scenarios, one more level after the diagram name names the scenario
by its swept parameters (``/axis/setpoint_deg=2.5,seed=1/body/angle``; ``s<b>`` when
nothing tells the scenarios apart). Each write sends the newly logged rows of every signal
with one ``send_columns`` call per signal; nothing is sent per step. Every entity gets its
series names with the unit (``SeriesLines``, static), and the recording a default
blueprint: one time-series view per top-level block or subsystem, all scenarios in it
(``blueprint_for``). ``rerun`` is imported only when a sink is created.

A recording is written to a temporary file beside ``FILE.rrd`` and renamed to it at
``close``, so an interrupted run never leaves a half-written file under the final name
(an interrupted run is still closed and renamed: a shorter, valid recording). The encoded
bytes are written by this module, so a failed write (a full disk) is seen: the temporary
file is removed, nothing appears under the final name, and ``failed`` says why.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

from acsflow.runtime.results import Results, default_mode


def entity_path(diagram: str, key: str, scenario: int | str | None) -> str:
    """``wheel/rotor.speed`` in diagram ``axis`` -> ``/axis/wheel/rotor/speed``; a scenario
    (its index, or its entity-path part from ``scenario_parts``) adds a level."""
    block, _, port = key.rpartition(".")
    if isinstance(scenario, int):
        scenario = f"s{scenario}"
    head = f"/{diagram}" + (f"/{scenario}" if scenario is not None else "")
    return f"{head}/{block}/{port}"


def _text(value) -> str:
    import json

    return value if isinstance(value, str) else json.dumps(value, separators=(",", ":"))


def scenario_parts(labels: list[dict] | None, batch: int) -> list[str | None]:
    """The entity-path part per scenario: its swept parameters, ``k=v,k2=v2`` (escaped
    for Rerun); ``s<b>`` when they do not tell the scenarios apart; None for one scenario."""
    import rerun as rr

    if batch == 1:
        return [None]
    texts = [",".join(f"{k}={_text(v)}" for k, v in (s or {}).items())
             for s in (labels or [])]
    if len(texts) != batch or len(set(texts)) < batch or not all(texts):
        return [f"s{b}" for b in range(batch)]
    return [rr.escape_entity_path_part(t) for t in texts]


def group_of(key: str) -> str:
    """The top-level block or subsystem of a logged signal (``wheel/rotor.speed`` -> wheel)."""
    return key.rpartition(".")[0].split("/")[0]


def blueprint_for(diagram: str, keys, units: dict, parts: list[str | None]):
    """One time-series view per top-level block/subsystem (named with its signals' units),
    every scenario's series of it inside; laid out in a grid."""
    import rerun.blueprint as rrb

    groups: dict[str, list[str]] = {}
    for key in keys:
        groups.setdefault(group_of(key), []).append(key)
    views = []
    for group, members in groups.items():
        found = sorted({units.get(k) or "any" for k in members})
        views.append(rrb.TimeSeriesView(
            origin=f"/{diagram}", name=f"{group} [{', '.join(found)}]",
            contents=[entity_path(diagram, k, p) for k in members for p in parts]))
    return rrb.Blueprint(rrb.Grid(*views), collapse_panels=True)


class RerunSink:
    """Stream logged signals to an .rrd file (``path``) and/or a running viewer (``url``);
    ``scenarios``: per scenario, its swept parameters (entity names)."""

    def __init__(self, diagram: str, path: str | None = None, url: str | None = None,
                 blueprint=None, recording_id: str | None = None,
                 scenarios: list[dict] | None = None):
        import rerun as rr

        self.rr = rr
        self.diagram = diagram
        self.scenarios = scenarios
        self.parts: list[str | None] | None = None
        self.rec = rr.RecordingStream("acsflow", recording_id=recording_id or diagram)
        self.path = path
        self.tmp = None
        self.closed = False
        self.stream = self.fh = None
        self.failed: str | None = None  # why the recording could not be written
        if path is not None:
            folder = os.path.dirname(os.path.abspath(path))
            os.makedirs(folder, exist_ok=True)
            if url is None:  # the bytes are written here, so a full disk is an error
                self.stream = self.rec.binary_stream()
                if blueprint is not None:
                    self.rec.send_blueprint(blueprint)
            fd, self.tmp = tempfile.mkstemp(dir=folder, suffix=".rrd",
                                            prefix=f".{os.path.basename(path)}.tmp-")
            if url is None:
                self.fh = os.fdopen(fd, "wb")
            else:
                os.close(fd)
                self.rec.save(self.tmp, default_blueprint=blueprint)
        if url is not None:
            self.rec.connect_grpc(url, default_blueprint=blueprint)
        self.sent = 0

    def _drain(self, flush: bool) -> None:
        """Write the encoded recording to the temporary file (once, at close: the SDK's
        reads do not concatenate into one valid file); a write error (a full disk) stops
        it: ``failed`` says why, the temporary file is removed."""
        if self.stream is None:
            return
        data = self.stream.read(flush=flush)
        if not data or self.fh is None:
            return
        try:
            self.fh.write(data)
            if flush:
                self.fh.flush()
                os.fsync(self.fh.fileno())
        except OSError as exc:
            self.failed = exc.strerror or type(exc).__name__
            self._discard()

    def _discard(self) -> None:
        if self.fh is not None:
            try:
                self.fh.close()
            except OSError:
                pass
            self.fh = None
        if self.tmp is not None and os.path.exists(self.tmp):
            os.unlink(self.tmp)
        self.tmp = None

    @classmethod
    def for_plan(cls, plan, path: str | None = None, url: str | None = None,
                 scenarios: list[dict] | None = None) -> RerunSink:
        """A sink whose recording carries the default blueprint of ``plan``'s logged
        signals (``blueprint_for``)."""
        name = plan.diagram.name
        parts = scenario_parts(scenarios, plan.batch)
        blueprint = blueprint_for(name, [s.key for s in plan.logged],
                                  {s.key: s.unit for s in plan.logged}, parts)
        return cls(name, path=path, url=url, blueprint=blueprint, scenarios=scenarios)

    def _names(self, results: Results) -> None:
        """Series names with units, static on each entity (once, at the first write)."""
        rr = self.rr
        for key, values in results.signals.items():
            unit = results.units.get(key)
            n = int(np.prod(values.shape[2:], dtype=int))
            for part in self.parts:
                label = "" if part is None else f" {part.replace(chr(92), '')}"
                names = [f"{key}{f'[{c}]' if values.ndim > 2 else ''} [{unit or 'any'}]{label}"
                         for c in range(n)]
                self.rec.log(entity_path(self.diagram, key, part),
                             rr.SeriesLines(names=names), static=True)

    def write(self, results: Results, filled: int) -> None:
        start, stop = self.sent, filled
        if stop <= start:
            return
        rr = self.rr
        if self.parts is None:
            batch = next(iter(results.signals.values())).shape[1] if results.signals else 1
            self.parts = scenario_parts(self.scenarios, batch)
            self._names(results)
        index = [rr.TimeColumn("sim_time", duration=results.time[start:stop])]
        for key, values in results.signals.items():
            chunk = values[start:stop]
            for b, part in enumerate(self.parts):
                scalars = np.ascontiguousarray(chunk[:, b].reshape(stop - start, -1))
                path = entity_path(self.diagram, key, part)
                self.rec.send_columns(path, indexes=index,
                                      columns=rr.Scalars.columns(scalars=scalars))
        self.sent = stop

    def close(self, results: Results | None = None) -> None:
        """Flush and close the recording, then move it under its final name (once)."""
        if self.closed:
            return
        self.closed = True
        self._drain(flush=True)
        self.rec.disconnect()
        if self.fh is not None:
            try:
                self.fh.close()
            except OSError as exc:
                self.failed = exc.strerror or type(exc).__name__
                self._discard()
            self.fh = None
        if self.tmp is not None:
            os.chmod(self.tmp, default_mode())
            os.replace(self.tmp, self.path)
            self.tmp = None


def read_rrd(path: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Read scalar series back from an .rrd: entity path -> (time s, values (T, n))."""
    from rerun.chunk import RrdReader

    parts: dict[str, list] = {}
    for chunk in RrdReader(path).stream().to_chunks():
        batch = chunk.to_record_batch()
        if "Scalars:scalars" not in batch.schema.names:
            continue
        t = batch.column("sim_time").cast("int64").to_numpy() / 1e9
        v = np.array(batch.column("Scalars:scalars").to_pylist(), dtype=float)
        parts.setdefault(str(chunk.entity_path), []).append((t, v))
    out = {}
    for path, pieces in parts.items():
        t = np.concatenate([p[0] for p in pieces])
        v = np.concatenate([p[1] for p in pieces])
        order = np.argsort(t, kind="stable")
        out[path] = (t[order], v[order])
    return out


def read_blueprint(path: str) -> dict[str, list[str]]:
    """The default blueprint of an .rrd: time-series view name -> its entity paths."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    names, contents = {}, {}
    for store in reader.blueprints():
        for chunk in reader.stream(store=store).to_chunks():
            batch = chunk.to_record_batch()
            entity = str(chunk.entity_path)
            if "ViewBlueprint:display_name" in batch.schema.names:
                names[entity] = batch.column("ViewBlueprint:display_name").to_pylist()[-1][0]
            if "ViewContents:query" in batch.schema.names:
                contents[entity.rpartition("/")[0]] = batch.column(
                    "ViewContents:query").to_pylist()[-1]
    return {names[v]: contents.get(v, []) for v in names}


def read_series_names(path: str) -> dict[str, list[str]]:
    """Entity path -> its series names (``SeriesLines``) in an .rrd."""
    from rerun.chunk import RrdReader

    out = {}
    for chunk in RrdReader(path).stream().to_chunks():
        batch = chunk.to_record_batch()
        if "SeriesLines:names" in batch.schema.names:
            out[str(chunk.entity_path)] = batch.column("SeriesLines:names").to_pylist()[-1]
    return out
