"""How a three-axis run held its attitude: error per axis, lost stretches, recovery times.

The error is the wrapped difference of the logged roll, pitch, yaw (3-2-1 Euler angles,
Body3Axis.angle) and the setpoint, in degrees; for small roll and pitch it is each axis's
own error (the small-angle meaning of the thesis). A fault is *non-compensable* when its
axis leaves ``SPEC_DEG`` while the fault is applied, outside the ``STEP_MIN`` after each
setpoint change (the record's start counts as one) and outside the minutes an earlier
fault on the same wheel is still applied (our definition: the wheel could not hold the
attitude); its recovery time runs from the fault's removal to the first sample after which
the error stays within ``SETTLE_DEG`` for ``HOLD_MIN``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from acsflow.fdi.plant import AXES

LOST_DEG, EPISODE_GAP_MIN = 10.0, 5.0
"""An attitude error above LOST_DEG is a loss of control (the issue's measure); stretches
less than EPISODE_GAP_MIN apart are one episode."""
SPEC_DEG = 1.0
"""A fault whose axis leaves this while applied is non-compensable (our choice)."""
SETTLE_DEG, HOLD_MIN = 0.1, 10.0
"""Recovered: back within SETTLE_DEG and staying there for HOLD_MIN."""
STEP_MIN = 30.0
"""The setpoint's own step response: this long after a change is not held against a fault."""


def error_deg(angle: np.ndarray, setpoint: np.ndarray) -> np.ndarray:
    """Wrapped angle - setpoint, deg, in (-180, 180]; any shape."""
    d = np.degrees(np.asarray(angle) - np.asarray(setpoint))
    return 180.0 - np.mod(180.0 - d, 360.0)


def stretches(time_min: np.ndarray, above: np.ndarray,
              merge_min: float = 0.0) -> list[tuple[float, float | None]]:
    """(start, end or None if still above at the record end) of every run of True; runs
    less than ``merge_min`` apart count as one (an error swinging about the limit)."""
    o = np.concatenate([[False], above, [False]])
    edges = np.flatnonzero(o[1:] != o[:-1])
    out: list[tuple[float, float | None]] = []
    for a, e in zip(edges[::2], edges[1::2], strict=True):
        end = float(time_min[e]) if e < time_min.size else None
        if out and out[-1][1] is not None and time_min[a] - out[-1][1] < merge_min:
            out[-1] = (out[-1][0], end)
        else:
            out.append((float(time_min[a]), end))
    return out


@dataclass(frozen=True)
class FaultRecovery:
    """One fault on its axis: the worst error while applied and the recovery after removal."""

    axis: str
    kind: str
    value: float
    onset_min: float
    removal_min: float | None  # None: never removed
    max_error_deg: float
    recovery_min: float | None  # None: compensable (never left spec) or not recovered

    @property
    def compensable(self) -> bool:
        return self.max_error_deg <= SPEC_DEG


@dataclass(frozen=True)
class Summary:
    """Attitude of one scenario: max error per axis, stretches above LOST_DEG per axis,
    and every fault's recovery."""

    max_error_deg: dict[str, float]
    lost: dict[str, list[tuple[float, float | None]]]
    faults: list[FaultRecovery]

    def lost_on_healthy(self, faulty: tuple[str, ...]) -> int:
        """Stretches above LOST_DEG on the axes whose wheel had no fault."""
        return sum(len(v) for a, v in self.lost.items() if a not in faulty)

    def lines(self, faulty: tuple[str, ...]) -> list[str]:
        """Markdown: the per-axis table and the non-compensable faults' recoveries."""
        out = ["| axis | wheel | max attitude error (deg) | stretches > 10 deg (min) |",
               "|---|---|---|---|"]
        for a in AXES:
            spans = ", ".join(f"{s:.0f}-{'end' if e is None else f'{e:.0f}'}"
                              for s, e in self.lost[a]) or "none"
            out.append(f"| {a} | {'faulty' if a in faulty else 'healthy'} | "
                       f"{self.max_error_deg[a]:.2f} | {spans} |")
        hard = [f for f in self.faults if not f.compensable]
        out += ["", f"Healthy-axis stretches above {LOST_DEG:g} deg: "
                    f"{self.lost_on_healthy(faulty)}. Non-compensable faults (error above "
                    f"{SPEC_DEG:g} deg while applied): {len(hard)}", ""]
        if hard:
            out += ["| axis | fault | applied (min) | max error (deg) | recovered within "
                    f"{SETTLE_DEG:g} deg after removal (min) |", "|---|---|---|---|---|"]
            for f in hard:
                what = (f"V_bus 8 -> {f.value:g} V" if f.kind == "vbus"
                        else f"current 1 -> {f.value:g} A")
                rec = "not recovered" if f.recovery_min is None else f"{f.recovery_min:.1f}"
                off = "end" if f.removal_min is None else f"{f.removal_min:g}"
                out.append(f"| {f.axis} | {what} | {f.onset_min:g}-{off} | "
                           f"{f.max_error_deg:.2f} | {rec} |")
        return out


def minutes_since_change(setpoint: np.ndarray, sample_s: float) -> np.ndarray:
    """Minutes (B, T) since the setpoint (B, T) last changed between samples, from the first
    sample before any: the attitude spec's clock (its 30 min after a change excepted)."""
    setpoint = np.atleast_2d(setpoint)
    k = np.arange(setpoint.shape[1])
    changed = np.zeros(setpoint.shape, dtype=bool)
    changed[:, 1:] = setpoint[:, 1:] != setpoint[:, :-1]
    return (k - np.maximum.accumulate(np.where(changed, k, 0), axis=1)) * sample_s / 60.0


def summarise(time_min: np.ndarray, angle: np.ndarray, setpoint: np.ndarray,
              faults) -> Summary:
    """The attitude of one scenario: ``angle``, ``setpoint`` (T, 3) rad; its ``faults``
    (fdi/vocabulary.py Faults, e.g. fdi.studies.three_axis.truth)."""
    err = np.abs(error_deg(angle, setpoint))
    sample_s = (time_min[1] - time_min[0]) * 60.0
    stepping = minutes_since_change(np.asarray(setpoint).T, sample_s).T < STEP_MIN
    lost = {a: stretches(time_min, err[:, i] > LOST_DEG, EPISODE_GAP_MIN)
            for i, a in enumerate(AXES)}
    hold = max(int(round(HOLD_MIN / (time_min[1] - time_min[0]))), 1)
    rows = []
    for f in faults:
        i = AXES.index(f.axis)
        on = (time_min >= f.onset_min) & (time_min < f.until_min()) & ~stepping[:, i]
        for g in faults:  # an earlier fault still applied on this axis owns those minutes
            if g.axis == f.axis and g.onset_min < f.onset_min:
                on &= ~((time_min >= g.onset_min) & (time_min < g.until_min()))
        worst = float(err[on, i].max()) if on.any() else 0.0
        rec = None
        if worst > SPEC_DEG:
            after = np.flatnonzero(time_min >= f.until_min())
            bad = np.concatenate([[0], np.cumsum(err[after, i] > SETTLE_DEG)])
            settled = np.flatnonzero(bad[hold:] == bad[:-hold])  # `hold` samples all settled
            if settled.size:
                rec = float(time_min[after[settled[0]]] - f.removal_min)
        rows.append(FaultRecovery(f.axis, f.kind, float(f.value), float(f.onset_min),
                                  f.removal_min, worst, rec))
    return Summary({a: float(err[:, i].max()) for i, a in enumerate(AXES)}, lost, rows)
