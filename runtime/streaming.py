"""Rerun streaming as a sink: columnar chunks on the ``sim_time`` timeline.

Entity paths mirror the diagram: ``/<diagram>/<block path>/<port>`` (one more level,
``/s<b>``, after the diagram name when the batch has several scenarios). Each write sends
the newly logged rows of every signal with one ``send_columns`` call per signal; nothing
is sent per step. ``rerun`` is imported only when a sink is created.

A recording is written to a temporary file beside ``FILE.rrd`` and renamed to it at
``close``, so an interrupted run never leaves a half-written file under the final name
(an interrupted run is still closed and renamed: a shorter, valid recording).
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

from acsflow.runtime.results import Results, default_mode


def entity_path(diagram: str, key: str, scenario: int | None) -> str:
    """``wheel/rotor.speed`` in diagram ``axis`` -> ``/axis/wheel/rotor/speed``."""
    block, _, port = key.rpartition(".")
    head = f"/{diagram}" + (f"/s{scenario}" if scenario is not None else "")
    return f"{head}/{block}/{port}"


class RerunSink:
    """Stream logged signals to an .rrd file (``path``) and/or a running viewer (``url``)."""

    def __init__(self, diagram: str, path: str | None = None, url: str | None = None,
                 blueprint=None, recording_id: str | None = None):
        import rerun as rr

        self.rr = rr
        self.diagram = diagram
        self.rec = rr.RecordingStream("acsflow", recording_id=recording_id or diagram)
        self.path = path
        self.tmp = None
        self.closed = False
        if path is not None:
            folder = os.path.dirname(os.path.abspath(path))
            os.makedirs(folder, exist_ok=True)
            fd, self.tmp = tempfile.mkstemp(dir=folder, suffix=".rrd",
                                            prefix=f".{os.path.basename(path)}.tmp-")
            os.close(fd)
            self.rec.save(self.tmp, default_blueprint=blueprint)
        if url is not None:
            self.rec.connect_grpc(url, default_blueprint=blueprint)
        self.sent = 0

    def write(self, results: Results, filled: int) -> None:
        start, stop = self.sent, filled
        if stop <= start:
            return
        rr = self.rr
        index = [rr.TimeColumn("sim_time", duration=results.time[start:stop])]
        for key, values in results.signals.items():
            chunk = values[start:stop]
            batch = chunk.shape[1]
            for b in range(batch):
                scalars = np.ascontiguousarray(chunk[:, b].reshape(stop - start, -1))
                path = entity_path(self.diagram, key, b if batch > 1 else None)
                self.rec.send_columns(path, indexes=index,
                                      columns=rr.Scalars.columns(scalars=scalars))
        self.sent = stop

    def close(self, results: Results | None = None) -> None:
        """Flush and close the recording, then move it under its final name (once)."""
        if self.closed:
            return
        self.closed = True
        self.rec.disconnect()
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
