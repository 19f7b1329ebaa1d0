"""The FDI vocabulary: scenarios, true faults, declarations and their matches. Times in min.

Every study, campaign and scenario file speaks it: a :class:`Scenario` is per axis (or per
wheel of an array) its :class:`Conditions`, its true :class:`Fault` s, a noise seed and a
record length; a detector's flag gives :class:`Declaration` s; scoring pairs each fault
with its first declaration (:class:`Match`). ``removal_min=None`` means "never removed";
where a block needs a number for it (a FaultSchedule row), :func:`never_min` is that
number, written by the conversions to diagram parameters (fdi/scenarios/parameters.py).

Magnitude classes are our choice (they bracket the section 4.1 faults) **[R]**: V_bus small
4-5 V, medium 2-4 V, large < 2 V (nominal 8 V); current limit small 0.4-0.6 A, medium
0.2-0.4 A, large < 0.2 A (nominal 1 A). Lower bounds are inclusive, upper bounds exclusive
except the top of "small".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

KINDS = ("vbus", "current")
"""The wheel faults a FaultSchedule applies: bus voltage [V], motor current limit [A]."""
LOSS = "loss"
"""A total wheel loss (arrays): V_bus 0 from the onset, never removed."""
NOMINAL = {"vbus": 8.0, "current": 1.0}
"""The healthy values [V, A] (Table 2.3)."""
CLASSES = {"vbus": {"large": (0.0, 2.0), "medium": (2.0, 4.0), "small": (4.0, 5.0)},
           "current": {"large": (0.0, 0.2), "medium": (0.2, 0.4), "small": (0.4, 0.6)}}
"""Magnitude class -> [low, high) of the faulty value per kind."""


def magnitude_class(kind: str, value: float) -> str:
    """'small' | 'medium' | 'large' for a faulty ``value`` (V or A) of ``kind``."""
    for name, (lo, hi) in CLASSES[kind].items():
        if lo <= value < hi or (name == "small" and value == hi):
            return name
    raise ValueError(f"{kind} value {value} is outside the magnitude classes {CLASSES[kind]}")


def never_min(end_min: float) -> float:
    """The time [min] a block is given for "never" in a run of ``end_min`` minutes: one
    minute past its last sample (a fault row's removal, the onset of a row that never
    acts, a padding setpoint change) **[R]**."""
    return float(end_min) + 1.0


@dataclass(frozen=True)
class Fault:
    """One true wheel fault: ``value`` (V or A; a loss: 0 V) acting for onset_min <= t <
    removal_min on the wheel of ``axis`` (roll/pitch/yaw, or w1..wN of an array);
    ``removal_min`` None: never removed."""

    axis: str
    kind: str
    value: float
    onset_min: float
    removal_min: float | None = None

    def __post_init__(self):
        if self.kind not in (*KINDS, LOSS) or not self.value >= 0 or not self.onset_min >= 0 \
                or (self.removal_min is not None and not self.removal_min > self.onset_min):
            raise ValueError(f"bad fault {self}")

    @property
    def magnitude(self) -> str:
        """Its magnitude class (a loss: 'large'); ValueError outside the classes."""
        return "large" if self.kind == LOSS else magnitude_class(self.kind, self.value)

    @property
    def applied(self) -> str:
        """The fault written as the wheel sees it: 'V_bus 8 -> 3 V', 'current 1 -> 0.3 A'."""
        if self.kind == "current":
            return f"current 1 -> {self.value:g} A"
        return f"V_bus 8 -> {self.value:g} V"

    def until_min(self, end_min: float = math.inf) -> float:
        """Its removal, or ``end_min`` (default +inf) when it is never removed."""
        return end_min if self.removal_min is None else self.removal_min

    def covers(self, t_min: float, grace_min: float) -> bool:
        """``t_min`` lies in [onset, removal + grace] (the score's window)."""
        return self.onset_min <= t_min <= self.until_min() + grace_min


@dataclass(frozen=True)
class Declaration:
    """A declared fault: its wheel ``axis``, the declaration time and the start of the
    excursion that led to it [min], the magnitude class the decision gave (None: none),
    the torque deficit at the declaration [N·m] (NaN: not computed)."""

    axis: str
    time_min: float
    onset_min: float
    magnitude: str | None = None
    deficit_nm: float = math.nan


@dataclass(frozen=True)
class Match:
    """A true fault and the first declaration on its wheel in its window (None: missed)."""

    fault: Fault
    declaration: Declaration | None = None

    @property
    def delay_min(self) -> float:
        """Declaration - onset [min] (NaN: missed)."""
        d = self.declaration
        return math.nan if d is None else d.time_min - self.fault.onset_min


def match(declared, faults, grace_min: float = 60.0) -> tuple[list[Match], list[Declaration]]:
    """Pair each fault with the first declaration (by time) on its wheel within [onset,
    removal + grace]. Later declarations in that window (the residual re-entering the
    band, e.g. at a setpoint change, and leaving it again) repeat the same fault; the
    declarations in no fault's window are the false alarms."""
    declared = sorted(declared, key=lambda d: d.time_min)

    def window(f: Fault, d: Declaration) -> bool:
        return d.axis == f.axis and f.covers(d.time_min, grace_min)

    pairs = [Match(f, next((d for d in declared if window(f, d)), None)) for f in faults]
    extra = [d for d in declared if not any(window(f, d) for f in faults)]
    return pairs, extra


@dataclass(frozen=True)
class Conditions:
    """One axis's (or an array wheel's) run conditions; None: the diagram's own value.

    The setpoint held from t = 0 [deg] and its later ``changes_min``/``changes_deg`` (None:
    a diagram without a schedule), the wheel's initial speed ``omega0`` [rad/s] and bearing
    ``temperature_c`` [degC], the disturbance's sustained ``bias`` and orbital
    ``amplitude`` [N·m] with its ``phase`` [rad], its noise as a multiple ``sigma_factor``
    of eq 2.34's sigma, momentum dumping on/off."""

    axis: str
    setpoint_deg: float | None = None
    changes_min: tuple | None = None
    changes_deg: tuple | None = None
    omega0: float | None = None
    temperature_c: float | None = None
    bias: float | None = None
    amplitude: float | None = None
    phase: float | None = None
    sigma_factor: float | None = None
    momentum_dump: bool | None = None


@dataclass(frozen=True)
class Scenario:
    """One run: ``axes`` (one for a one-axis diagram, else roll, pitch, yaw), ``wheels``
    (an array's w1..wN: omega0 and temperature; empty: the axes' own wheels), the true
    ``faults`` by onset, the noise ``seed`` and the record length (None: the diagram's),
    a ``name`` and the motor ripple's scale (Table 4.5)."""

    axes: tuple[Conditions, ...]
    faults: tuple[Fault, ...] = ()
    seed: int | None = None
    duration_min: float | None = None
    name: str = ""
    wheels: tuple[Conditions, ...] = ()
    ripple_scale: float = 1.0

    def axis(self, name: str) -> Conditions:
        """The conditions of axis (or wheel) ``name``."""
        return next(c for c in (*self.axes, *self.wheels) if c.axis == name)

    def faults_on(self, axis: str, kind: str) -> list[Fault]:
        """The faults of ``kind`` on ``axis``'s wheel (a loss counts as V_bus)."""
        return [f for f in self.faults if f.axis == axis
                and (f.kind == kind or (kind == "vbus" and f.kind == LOSS))]
