"""Phase-by-phase detection status of one fault run (thesis Tables 4.1-4.4).

The thesis splits the time after a fault onset (t = 100 min) into the transient phase
T.P. (100-120 min), the intermediate phase I.P. (120-160 min) and the steady state S.S.
(after 160 min, here up to the record end) and gives one cell per phase: 'UD', 'D',
'D with 4.4 min delay', 'D after t = 155.3 min (35.3 min delay)' or 'D but ambiguous from
t = 125.2 min to t = 131.3 min (6.1 min)'. The input is the boolean ``outside`` record of
the filtered residual (see ``decision.decide``); times are in minutes.

Rules per phase [start, end) (its samples only, except for the look-ahead below):

- ``UD``: never outside in the phase.
- ``D``: outside from the first crossing to the phase end without a gap; ``delay_min`` is
  the first crossing minus the phase start (0 when outside at the phase start).
- ``D_ambiguous``: outside at some time, then inside again before the phase end.
  ``ambiguous_from_min`` is the first return inside after the first crossing and
  ``ambiguous_to_min`` the start of the final outside run. When the phase ends inside, the
  interval ends where the residual leaves the band again after the phase end (as in the
  thesis's I.P. cells 'to t = 160.9 min'); it stays open (None) when it does not leave it
  again before the record end, or with ``look_ahead=False``.
- ``detect_after_min``: start of the final outside run within the phase (None when the
  phase ends inside), the X of the thesis's 'D after t = X' cells.

A phase with no samples (the record ends before it starts) raises ValueError; a phase
that the record covers only in part is classified on the samples it has.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PHASES = (("TP", 0.0, 20.0), ("IP", 20.0, 60.0), ("SS", 60.0, np.inf))
"""Thesis phases (name, start, end) in minutes after the fault onset."""
_EPS = 1e-9


@dataclass(frozen=True)
class Cell:
    """One phase of one fault run; times are absolute minutes, ``delay_min`` counts
    from ``start_min`` (the phase start). Fields that do not apply are None."""

    phase: str
    status: str
    delay_min: float | None
    ambiguous_from_min: float | None
    ambiguous_to_min: float | None
    detect_after_min: float | None
    start_min: float


def classify(time_min, outside, onset_min: float = 100.0, phases=PHASES, *,
             look_ahead: bool = True) -> list[Cell]:
    """Cells of one run: ``time_min`` (T,) sample times, ``outside`` (T,) booleans;
    ``phases`` are (name, start, end) in minutes after ``onset_min``."""
    t = np.asarray(time_min, dtype=float)
    out = np.asarray(outside, dtype=bool)
    if t.ndim != 1 or out.shape != t.shape:
        raise ValueError("time_min and outside must be 1-D arrays of the same length")
    return [_cell(t, out, name, onset_min + a, onset_min + b, look_ahead)
            for name, a, b in phases]


def classify_batch(time_min, outside, onset_min=100.0, phases=PHASES, *,
                   look_ahead: bool = True) -> list[list[Cell]]:
    """Cells of B runs: ``outside`` (B, T); ``onset_min`` a scalar or (B,)."""
    out = np.atleast_2d(np.asarray(outside, dtype=bool))
    onsets = np.broadcast_to(np.asarray(onset_min, dtype=float), out.shape[:1])
    return [classify(time_min, row, float(onset), phases, look_ahead=look_ahead)
            for row, onset in zip(out, onsets, strict=True)]


def _cell(t, out, name, start, end, look_ahead) -> Cell:
    idx = np.flatnonzero((t >= start - _EPS) & (t < end - _EPS))
    if idx.size == 0:
        raise ValueError(f"phase {name} ({start:g}-{end:g} min) has no samples")
    o = out[idx]
    if not o.any():
        return Cell(name, "UD", None, None, None, None, start)
    first = int(np.argmax(o))
    delay = 0.0 if first == 0 else float(t[idx[first]] - start)
    detect_after = None
    if o[-1]:  # the final outside run starts after the last inside sample
        final = 0 if o.all() else idx.size - int(np.argmax(~o[::-1]))
        detect_after = float(t[idx[final]])
    if o[first:].all():
        return Cell(name, "D", delay, None, None, detect_after, start)
    gap = first + int(np.argmax(~o[first:]))
    if o[-1]:
        to = detect_after
    else:
        later = np.flatnonzero(out[idx[-1] + 1:]) if look_ahead else np.empty(0, int)
        to = float(t[idx[-1] + 1 + later[0]]) if later.size else None
    return Cell(name, "D_ambiguous", delay, float(t[idx[gap]]), to, detect_after, start)


_DETECTED = {"IP": "D after t = {t:.1f} min ({d:.1f} min delay)",
             "SS": "D with {d:.1f} min delay t = {t:.1f} min"}
_DETECTED_DEFAULT = "D with {d:.1f} min delay"


def cell_text(cell: Cell) -> str:
    """The cell as the thesis prints it, e.g. 'D with 4.4 min delay', 'UD'."""
    if cell.status == "UD":
        return "UD"
    if cell.delay_min:
        text = _DETECTED.get(cell.phase, _DETECTED_DEFAULT).format(
            t=cell.start_min + cell.delay_min, d=cell.delay_min)
    else:
        text = "D"
    if cell.status == "D_ambiguous":
        a, b = cell.ambiguous_from_min, cell.ambiguous_to_min
        text += (f" but ambiguous after t = {a:.1f} min" if b is None else
                 f" but ambiguous from t = {a:.1f} min to t = {b:.1f} min ({b - a:.1f} min)")
    return text
