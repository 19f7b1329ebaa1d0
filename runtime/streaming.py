"""Rerun streaming as a sink: columnar chunks on the ``sim_time`` timeline.

Entity paths mirror the diagram: ``/<diagram>/<block path>/<port>`` (``/axis/wheel/speed``
for the logged ``wheel.speed``, ``/axis/wheel/rotor/speed`` for ``wheel/rotor.speed``). When
the batch has several scenarios, one more level after the diagram name names the scenario
by its swept parameters (``/axis/setpoint_deg=2.5,seed=1/body/angle``; ``s<b>`` when
nothing tells the scenarios apart). Each write sends the newly logged rows of every signal
with one ``send_columns`` call per signal; nothing is sent per step. Every entity gets its
series names with the unit (``SeriesLines``, static), and the recording a default
blueprint: one time-series view per top-level block or subsystem and unit, all scenarios in
it, in a grid, every view showing the whole run (``blueprint_for``, ``time_series_view``).
``rerun`` is imported only when a sink is created.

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


TIMELINE = "sim_time"


def whole_run():
    """A view's time range: the whole run, both ends unbounded (the viewer's default
    follows the time cursor)."""
    import rerun.blueprint as rrb

    return rrb.VisibleTimeRange(TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                end=rrb.TimeRangeBoundary.infinite())


def time_series_view(origin: str, name: str, contents=None, y_range=None):
    """A time-series view of the whole run: every sample queried (:func:`whole_run`) and
    the time axis spanning them all, its legend on; ``y_range`` (lo, hi) fixes the value
    axis (default: fitted to the data)."""
    import rerun as rr
    import rerun.blueprint as rrb

    everything = rr.encodings.TimeRange(start=rrb.TimeRangeBoundary.infinite(),
                                        end=rrb.TimeRangeBoundary.infinite())
    kw = {} if contents is None else {"contents": contents}
    if y_range is not None:
        kw["axis_y"] = rrb.archetypes.ScalarAxis(range=[float(y_range[0]), float(y_range[1])])
    return rrb.TimeSeriesView(origin=origin, name=name, time_ranges=[whole_run()],
                              axis_x=rrb.archetypes.TimeAxis(view_range=everything),
                              plot_legend=rrb.PlotLegend(visible=True), **kw)


def blueprint(*parts):
    """A recording's blueprint: ``parts`` (containers), the side panels collapsed and the
    time cursor following the latest sample, on the ``sim_time`` timeline."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(*parts, rrb.TimePanel(timeline=TIMELINE, play_state="following"),
                         collapse_panels=True)


def group_of(key: str) -> str:
    """The top-level block or subsystem of a logged signal (``wheel/rotor.speed`` -> wheel)."""
    return key.rpartition(".")[0].split("/")[0]


def signal_views(diagram: str, keys, units: dict, parts: list[str | None]) -> list:
    """One time-series view per top-level block/subsystem and unit (``wheel [rad/s]``,
    ``wheel [A]``: one scale per view), every scenario's series of it inside."""
    groups: dict[tuple[str, str], list[str]] = {}
    for key in keys:
        groups.setdefault((group_of(key), units.get(key) or "any"), []).append(key)
    return [time_series_view(f"/{diagram}", f"{group} [{unit}]",
                             [entity_path(diagram, k, p) for k in members for p in parts])
            for (group, unit), members in groups.items()]


def blueprint_for(diagram: str, keys, units: dict, parts: list[str | None]):
    """:func:`signal_views` laid out in a grid, every view the whole run."""
    import rerun.blueprint as rrb

    return blueprint(rrb.Grid(*signal_views(diagram, keys, units, parts)))


class RerunSink:
    """Stream logged signals to an .rrd file (``path``) and/or a running viewer (``url``);
    ``scenarios``: per scenario, its swept parameters (entity names); ``names``: a series
    name per signal key (default the key); ``final_blueprint``: a callable whose blueprint
    is sent at ``close`` (one that depends on the data): the file then carries that one
    alone, a viewer gets ``blueprint`` first."""

    def __init__(self, diagram: str, path: str | None = None, url: str | None = None,
                 blueprint=None, recording_id: str | None = None,
                 scenarios: list[dict] | None = None, names: dict[str, str] | None = None,
                 final_blueprint=None):
        import rerun as rr

        self.rr = rr
        self.diagram = diagram
        self.names = names or {}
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
                if blueprint is not None and final_blueprint is None:
                    self.rec.send_blueprint(blueprint)
            fd, self.tmp = tempfile.mkstemp(dir=folder, suffix=".rrd",
                                            prefix=f".{os.path.basename(path)}.tmp-")
            if url is None:
                self.fh = os.fdopen(fd, "wb")
            else:
                os.close(fd)
                self.rec.save(self.tmp, default_blueprint=None if final_blueprint else blueprint)
        if url is not None:
            self.rec.connect_grpc(url, default_blueprint=blueprint)
        self.final_blueprint = final_blueprint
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
        """Series names with units, static on each entity (once, at the first write): the
        signal's key, or its name in ``names``."""
        rr = self.rr
        for key, values in results.signals.items():
            unit = results.units.get(key)
            n = int(np.prod(values.shape[2:], dtype=int))
            for part in self.parts:
                label = "" if part is None else f" {part.replace(chr(92), '')}"
                base = self.names.get(key, key)
                names = [f"{base}{f'[{c}]' if values.ndim > 2 else ''} [{unit or 'any'}]{label}"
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
        index = [rr.TimeColumn(TIMELINE, duration=results.times(start, stop))]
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
        if self.final_blueprint is not None:  # before the last bytes are drained
            self.rec.send_blueprint(self.final_blueprint())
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


CONTAINER_KINDS = {1: "tabs", 2: "horizontal", 3: "vertical", 4: "grid"}
"""Rerun's ContainerKind codes (rerun.blueprint.components.ContainerKind)."""


def _boundary(union) -> str | float:
    """One end of a VisibleTimeRange: 'infinite', or ('cursor' | 'absolute', seconds)."""
    code = union.type_codes[0].as_py()
    if code == 3:
        return "infinite"
    value = union.field(code).to_pylist()
    kind = {1: "cursor", 2: "absolute"}.get(code, "none")
    return f"{kind} {value[0] / 1e9 if value else 0.0:g} s"


def read_layout(path: str) -> dict:
    """The default blueprint of an .rrd as the viewer reads it: the root container as
    ``{"kind": tabs|horizontal|vertical|grid, "name", "grid_columns", "children": [...]}``,
    views as ``{"kind": "view", "name", "origin", "contents", "time_ranges": [(timeline,
    start, end)], "y_range": (lo, hi) when fixed}`` with ends 'infinite' or
    'cursor|absolute N s'. A blueprint sent again (a live sink's last) replaces the first."""
    import uuid

    import pyarrow as pa
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    nodes: dict[str, dict] = {}
    root = None
    for store in reader.blueprints():
        for chunk in reader.stream(store=store).to_chunks():
            batch = chunk.to_record_batch()
            entity = str(chunk.entity_path).lstrip("/")
            cols = batch.schema.names

            def last(name, cols=cols, batch=batch):
                return batch.column(name).to_pylist()[-1] if name in cols else None

            if "ViewportBlueprint:root_container" in cols:
                raw = bytes(last("ViewportBlueprint:root_container")[0])
                root = f"container/{uuid.UUID(bytes=raw)}"
            owner, _, part = entity.rpartition("/")
            if entity.startswith("container/"):
                node = nodes.setdefault(entity, {"children": []})
                node["kind"] = CONTAINER_KINDS[last("ContainerBlueprint:container_kind")[0]]
                node["name"] = (last("ContainerBlueprint:display_name") or [None])[0]
                node["grid_columns"] = (last("ContainerBlueprint:grid_columns") or [None])[0]
                node["children"] = [c.lstrip("/") for c in
                                    last("ContainerBlueprint:contents") or []]
            elif entity.startswith("view/") and owner == "view":
                node = nodes.setdefault(entity, {"contents": [], "time_ranges": []})
                node.update(kind="view",
                            name=(last("ViewBlueprint:display_name") or [None])[0],
                            origin=(last("ViewBlueprint:space_origin") or [None])[0])
            elif part == "ViewContents":
                nodes.setdefault(owner, {"time_ranges": []})["contents"] = \
                    last("ViewContents:query")
            elif part == "ScalarAxis" and "ScalarAxis:range" in cols:
                nodes.setdefault(owner, {"contents": [], "time_ranges": []})["y_range"] = \
                    tuple(last("ScalarAxis:range")[0])
            elif part == "VisibleTimeRanges":
                ranges = batch.column("VisibleTimeRanges:ranges")
                items = pa.concat_arrays([ranges.chunk(-1)]).values if isinstance(
                    ranges, pa.ChunkedArray) else ranges.values
                rng = items.field("range")
                nodes.setdefault(owner, {"contents": []})["time_ranges"] = [
                    (items.field("timeline")[i].as_py(), _boundary(rng.field("start")[i:i + 1]),
                     _boundary(rng.field("end")[i:i + 1])) for i in range(len(items))]

    def build(key):
        node = dict(nodes[key])
        if node.get("kind") != "view":
            node["children"] = [build(c) for c in node.get("children", []) if c in nodes]
        return node

    return build(root)
