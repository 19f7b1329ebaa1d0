"""Playback of recorded signals: FromRecords, the source that replays logged telemetry.

A detector, a decision chain or any subsystem can then run on what a closed-loop run
logged (acsflow.api.replay wires one FromRecords to each inport of a subsystem file).
"""

from __future__ import annotations

import numpy as np

from acsflow.blocks._core import Block, ColsOf, Out, Param, Rate, StateVar


class FromRecords(Block):
    """Recorded samples played back.  y = records[k] at the k-th hit (t = k·period_s)

    One row per hit: the first hit (t = 0) plays row 0, and the output is held between
    hits (zero-order hold). ``records`` is one scenario's record, (T,) for a scalar
    signal or (T, n) for an n-vector; a batch gives one record per scenario
    (``--batch``, or api.replay's (T, B[, n]) arrays), all of the same shape. A run
    needs a row for every hit: records shorter than duration / period_s + 1 rows are a
    one-line error before the run.

    Example
    -------
    ``torque: {type: FromRecords, params: {records: [0.0, 1.0e-3, 2.0e-3], period_s: 6.0}}``
    """

    outputs = (Out("y", shape=ColsOf("records"), depends_on=()),)
    params = (
        Param("records", [0.0], unit="1", kind="array", doc="recorded samples, one row per hit"),
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
    )
    states = (StateVar("row", unit="1", initial=0.0, doc="hits so far: the row played next"),)
    rate = Rate.discrete("period_s")
    vectorized = False  # the row is data-dependent indexing

    @classmethod
    def check_values(cls, values):
        shape = np.shape(values["records"])
        if len(shape) not in (1, 2) or shape[0] < 1:
            return (f"records must be (T,) or (T, n) per scenario with T >= 1, got shape "
                    f"{shape}")
        return None

    @classmethod
    def check_run(cls, values, duration_s: float) -> str | None:
        rows = np.shape(values["records"])[0]
        need = int(np.floor(duration_s / float(values["period_s"]) + 1e-9)) + 1
        if rows < need:
            return (f"records too short: {rows} rows for {need} hits (a {duration_s:g}-s run "
                    f"at period_s = {float(values['period_s']):g} s)")
        return None

    @staticmethod
    def output(t, x, u, p):
        last = p.records.shape[0] - 1
        return (p.records[min(int(x[0]), last)] + 0.0,)  # a new value, never a view

    @staticmethod
    def update(t, x, u, p, w):
        return (x[0] + 1.0,)


BLOCKS = (FromRecords,)
"""The playback blocks, for the registry."""
