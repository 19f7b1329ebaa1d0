"""Occurrence and recovery events of one fault in a case study (thesis Table 4.6).

Inputs are one record: sample times ``time_min`` (T,), the filtered residual ``r`` (T,)
and the band ``lower``/``upper`` (T,), in N·m. The residual is inside the band when
lower <= r <= upper (as in ``decision.decide``); an event time is the time of the first
sample on the new side, and every result counts minutes from its reference time (the
onset for an occurrence, the removal for a recovery), as in Table 4.6.

Occurrence, searched over [onset, end]: the first crossing of either bound (the table's
'Detected with N delay' is this crossing, not the 20-min decision), the 20-min-confirmed
declaration (the first time an outside run that started after the onset has lasted
``persist_min``), the first exits below the lower / above the upper bound, and the first
return inside after the detection. A residual already outside at the onset (carried over
from an earlier fault) has not crossed: its run counts neither as detection nor
declaration.

Recovery, searched over [removal, end]. The thesis's faults leave the residual below the
band, and after the removal it first goes further down to the recovery undershoot, rises
through the lower bound ('reach the lower bound') and the upper bound, peaks at the
overshoot and falls back inside ('reenter the boundary'). The side of the excursion is
that of the last outside sample between onset and removal; for the upper side the same
reading applies mirrored (the undershoot is a maximum). Precisely:

- undershoot: the extremum in the excursion's direction before the residual first leaves
  the band on the opposite side (or before the window end); None when it is at the
  removal or at the window end (no turn seen);
- near / far bound: first entry through the excursion-side bound after the undershoot
  (after the removal if none) and the next exit through the opposite bound;
- re-entry: start of the final inside run when the window ends inside (0 if inside
  throughout), else None; ``transient_completed`` = a re-entry exists;
- overshoot: the extremum in the opposite direction between the undershoot (the removal
  if none) and the re-entry (the window end if none); None at either end.

The thesis's shape events (horizontal extension, ascent slowdown, reflection point) are
not computed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_EPS = 1e-9


@dataclass(frozen=True)
class Occurrence:
    """Minutes from the onset; None for events that do not occur in the window."""

    detection_delay_min: float | None
    detection_bound: str | None
    declaration_delay_min: float | None
    to_exceed_lower_min: float | None
    to_exceed_upper_min: float | None
    to_reenter_min: float | None


@dataclass(frozen=True)
class Recovery:
    """Minutes from the removal; ``side`` is the bound ('lower'/'upper') the residual was
    outside of during the fault. None for events that do not occur in the window."""

    side: str
    to_undershoot_min: float | None
    to_lower_bound_min: float | None
    to_upper_bound_min: float | None
    to_overshoot_min: float | None
    to_reenter_min: float | None
    transient_completed: bool


def occurrence(time_min, r, upper, lower, onset_min: float, end_min: float | None = None,
               persist_min: float = 20.0) -> Occurrence:
    """Occurrence events over [onset_min, end_min] (default: the record end)."""
    t, r, up, lo = _arrays(time_min, r, upper, lower)
    w = _window(t, onset_min, end_min)
    before = w.start - 1 if w.start > 0 else None
    below, above = r < lo, r > up
    out = below | above

    def first_exit(mask):
        prev = np.concatenate(([before is not None and mask[before]], mask[w][:-1]))
        return _first(mask[w] & ~prev)

    k_lo, k_up = first_exit(below), first_exit(above)
    k_det = min((k for k in (k_lo, k_up) if k is not None), default=None)
    tw = t[w] - onset_min
    if k_det is None:
        return Occurrence(None, None, None, None, None, None)
    bound = "lower" if k_det == k_lo else "upper"
    # start of the current outside run, per sample; runs carried over from before the onset
    # (outside at the window start and at the sample before it) are not this fault's
    o = out[w]
    start = np.maximum.accumulate(np.where(~o, np.arange(o.size), -1)) + 1
    carried = (start == 0) & (before is not None and out[before])
    lasted = tw - tw[np.minimum(start, o.size - 1)]
    k_dec = _first(o & ~carried & (lasted >= persist_min - _EPS))
    k_back = _first(~o, k_det)
    return Occurrence(float(tw[k_det]), bound, _at(tw, k_dec), _at(tw, k_lo), _at(tw, k_up),
                      _at(tw, k_back))


def recovery(time_min, r, upper, lower, onset_min: float, removal_min: float,
             end_min: float | None = None) -> Recovery | None:
    """Recovery events over [removal_min, end_min] (default: the record end); None when
    the residual was never outside between onset and removal (the thesis's 'None')."""
    t, r, up, lo = _arrays(time_min, r, upper, lower)
    fault = _window(t, onset_min, removal_min)
    seen = np.flatnonzero((r[fault] < lo[fault]) | (r[fault] > up[fault]))
    if seen.size == 0:
        return None
    k = fault.start + seen[-1]
    side = "lower" if r[k] < lo[k] else "upper"
    w = _window(t, removal_min, end_min)
    # mirrored so that the excursion is below the near bound n and the band is [n, f]
    y, n, f = (r[w], lo[w], up[w]) if side == "lower" else (-r[w], -up[w], -lo[w])
    tw = t[w] - removal_min
    short, beyond = y < n, y > f
    inside = ~short & ~beyond
    last = y.size - 1

    k_far = _first(beyond)
    k_u = int(np.argmin(y[: max(1, last + 1 if k_far is None else k_far)]))
    k_u = k_u if 0 < k_u < last else None
    k0 = k_u or 0
    # crossings at sample k: the side changed between k - 1 and k
    k_near = _step(~short[1:] & short[:-1], k0)
    k_exit = _step(beyond[1:] & ~beyond[:-1], (k_near or k0 + 1) - 1)
    k_re = None
    if inside[-1]:
        k_re = 0 if inside.all() else y.size - int(np.argmax(~inside[::-1]))
    stop = last if k_re is None else k_re
    k_o = k0 + int(np.argmax(y[k0: max(stop, k0) + 1]))
    k_o = k_o if k0 < k_o < stop else None
    near, far = _at(tw, k_near), _at(tw, k_exit)
    lower_t, upper_t = (near, far) if side == "lower" else (far, near)
    return Recovery(side, _at(tw, k_u), lower_t, upper_t, _at(tw, k_o), _at(tw, k_re),
                    k_re is not None)


def fault_events(time_min, r, upper, lower, onset_min: float, removal_min: float,
                 next_event_min: float | None = None,
                 persist_min: float = 20.0) -> tuple[Occurrence, Recovery | None]:
    """Both rows of Table 4.6 for one fault: the occurrence over [onset, removal] and the
    recovery over [removal, next_event_min] (default: the record end)."""
    occ = occurrence(time_min, r, upper, lower, onset_min, removal_min, persist_min)
    return occ, recovery(time_min, r, upper, lower, onset_min, removal_min, next_event_min)


def _arrays(*arrays):
    out = [np.asarray(a, dtype=float) for a in arrays]
    if out[0].ndim != 1 or any(a.shape != out[0].shape for a in out):
        raise ValueError("time_min, r, upper and lower must be 1-D arrays of one length")
    return out


def _window(t, start, end) -> slice:
    """Samples with start <= t <= end (end None: to the record end)."""
    end = np.inf if end is None else end
    idx = np.flatnonzero((t >= start - _EPS) & (t <= end + _EPS))
    if idx.size == 0:
        raise ValueError(f"no samples between t = {start:g} and {end:g} min")
    return slice(int(idx[0]), int(idx[-1]) + 1)


def _first(mask, start: int = 0) -> int | None:
    """Index of the first True at or after ``start``."""
    hit = np.flatnonzero(mask[start:])
    return None if hit.size == 0 else start + int(hit[0])


def _step(change, start: int) -> int | None:
    """Sample index of the first change (``change[j]``: between samples j and j + 1) at
    or after ``change[start]``."""
    j = _first(change, start)
    return None if j is None else j + 1


def _at(tw, k):
    return None if k is None else float(tw[k])
