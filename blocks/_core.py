"""The block contract: ports, parameters, states, rates and the `Block` base.

A block is a *class* that declares, once, what it is (class attributes) and computes with
pure static functions ("kernels") written for ONE scenario:

    output(t, x, u, p)        -> tuple of output values, in declared order
    derivative(t, x, u, p)    -> dx/dt: a tuple of nx values or an (nx,) array (continuous)
    update(t, x, u, p, w)     -> x at the next sample: a tuple or an (nx,) array (discrete)

``t`` is the simulation time in s, ``x`` the block's state (nx,) owned by the runtime,
``u`` a namedtuple of inputs (field = port name; a float for a scalar port, an array of
the port's shape otherwise), ``p`` a namedtuple of parameters (float, or an array of the
parameter's shape) and ``w`` the (noise,) standard-normal draws that the runtime makes from
a per-scenario seeded generator. Blocks hold no run-time values and no solver.

Batch axis. The runtime runs B scenarios at once and keeps every state, signal and result
with a leading batch axis. A block whose kernels are *elementwise* (``vectorized = True``,
the default: numpy ufuncs, arithmetic, indexing of state/vector elements by their first
index, and :mod:`acsflow.blocks.ops` for ``where``/``clip``) is called once for the whole
batch, every argument carrying the batch as an extra LAST axis (a scalar port is a (B,)
array, the state an (nx, B) array): numpy broadcasting does the rest. A block with
``vectorized = False`` is called once per scenario. Both backends run the same kernels: the
interpreter vectorised over the batch, the compiled backend as scalar code in one fused
numba loop per scenario (no array is allocated per step, hence its speed).
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

REQUIRED = object()
"""Sentinel default of a parameter that has no default."""


@dataclass(frozen=True)
class In:
    """An input port.

    ``shape``: a tuple of ints, ``"like:<input>"`` (same shape as another input),
    ``"param:<name>"`` (shape of a parameter's value) or ``"rows:<name>"`` /
    ``"cols:<name>"`` (a vector as long as a matrix parameter's rows / columns; a scalar
    when the parameter has fewer than two dimensions). ``unit`` None accepts any unit;
    ``"like:<input>"`` requires that input's unit (runtime/units.py checks units with pint).
    """

    name: str
    shape: tuple[int, ...] | str = ()
    unit: str | None = None
    dtype: str = "float64"
    doc: str = ""


@dataclass(frozen=True)
class Out:
    """An output port.

    ``depends_on``: the inputs this output reads directly (feedthrough). None, the
    default, means *all* inputs (conservative, as in Drake); ``()`` means state/time only.
    ``unit`` may be ``"like:<input>"`` to pass an input's unit through, or ``"of:<expr>"``
    to derive it from inputs and parameters (``"of:u*k"``; runtime/units.py).
    """

    name: str
    shape: tuple[int, ...] | str = ()
    unit: str | None = None
    dtype: str = "float64"
    depends_on: tuple[str, ...] | None = None
    doc: str = ""


@dataclass(frozen=True)
class Param:
    """A parameter: default, unit and bounds (``low``/``high``, inclusive unless *_open).

    ``static``: the value fixes the block's structure (a network layout, a buffer length),
    so one value serves the whole batch and the compiled loop bakes it in as a constant;
    another value is another structure (another compile), never another argument.
    """

    name: str
    default: Any = REQUIRED
    unit: str = "1"
    kind: str = "float"  # "float", "int", "bool" or "array"
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    doc: str = ""
    static: bool = False

    def as_array(self, value: Any) -> np.ndarray:
        """The value as the float64 array blocks receive (after :meth:`check` passed)."""
        return _as_array(value, self.kind)

    def stack(self, rows: list[np.ndarray]) -> np.ndarray | None:
        """The scenarios' values (each :meth:`as_array`) as one (B, ...) array; None when
        their shapes differ (a parameter type that can align them overrides this)."""
        return np.stack(rows) if len({r.shape for r in rows}) == 1 else None

    def check(self, value: Any) -> str | None:
        """Return a one-line complaint about ``value`` or None when it is acceptable."""
        arr = _as_array(value, self.kind)
        if isinstance(arr, str):
            return arr
        if self.kind != "array" and arr.ndim != 0:
            return f"expected a single {self.kind}, got shape {arr.shape}"
        if not np.all(np.isfinite(arr)):
            return "must be finite (got NaN or inf)"
        if self.low is not None:
            bad = arr <= self.low if self.low_open else arr < self.low
            if np.any(bad):
                return f"must be {'>' if self.low_open else '>='} {self.low:g}, got {_short(value)}"
        if self.high is not None:
            bad = arr >= self.high if self.high_open else arr > self.high
            if np.any(bad):
                op = "<" if self.high_open else "<="
                return f"must be {op} {self.high:g}, got {_short(value)}"
        return None


@dataclass(frozen=True)
class FileParam:
    """A parameter whose value is a data file (trained weights, threshold curves).

    In a diagram the value is a path, relative to the diagram file that writes it (a
    ``--set`` value: to the working directory). The loader checks that it names a regular
    file ending in ``ext`` of at most ``max_bytes``, then calls ``read(path)``, which must
    return the block's parameter values the file fills in (a dict; ``ValueError`` with a
    one-line reason for a bad file). Those parameters may not also be given in the
    diagram: a value set twice is an error, never a silent winner.
    """

    name: str
    read: Any  # Callable[[str], dict[str, Any]]
    ext: str = ".npz"
    max_bytes: int = 64 * 1024 * 1024
    doc: str = ""


def _as_array(value: Any, kind: str) -> np.ndarray | str:
    """Convert a parameter value to a float64 array, or return a complaint."""
    if isinstance(value, str):
        return f"expected a number, got the string {value!r}"
    if kind == "bool":
        if not isinstance(value, bool | np.bool_ | int) or value not in (0, 1):
            return f"expected true or false, got {_short(value)}"
        return np.asarray(float(value))
    if kind == "int" and not (isinstance(value, int | np.integer) and not isinstance(value, bool)):
        if not (isinstance(value, float) and value.is_integer()):
            return f"expected an integer, got {_short(value)}"
    if isinstance(value, bool) and kind != "bool":
        return f"expected a number, got {_short(value)}"
    try:
        arr = np.asarray(value, dtype=np.float64)
    except OverflowError:
        return f"number too large for a float64 (got {_short(value)})"
    except (TypeError, ValueError):
        return f"expected a number or a list of numbers, got {_short(value)}"
    if arr.size > 1_000_000:
        return f"array too large ({arr.size} elements)"
    return arr


def _short(value: Any, limit: int = 80) -> str:
    """``repr(value)``, cut to ``limit`` characters (values may be huge lists or numbers)."""
    try:
        text = repr(value)
    except ValueError:  # an int too long to print
        return f"an integer of more than {limit} digits"
    return text if len(text) <= limit else text[: limit - 3] + "..."


@dataclass(frozen=True)
class StateVar:
    """One named element block of the state vector; ``initial`` is a number or a param name.

    ``size`` is an int or ``"param:<name>"``: as many elements as that parameter's value
    (a vector integrator's ``x0``), which is then also the initial value.
    """

    name: str
    unit: str = "1"
    initial: float | str = 0.0
    size: int | str = 1

    def length(self, values: dict[str, Any]) -> int:
        """Number of elements for these parameter values (unbatched, or batched (B, ...))."""
        if isinstance(self.size, int):
            return self.size
        return int(np.size(values[self.size.partition(":")[2]]))


@dataclass(frozen=True)
class Rate:
    """When a block runs.

    kind ``continuous``: integrated, outputs evaluated at every integrator stage.
    kind ``discrete``: updated every ``period`` seconds (a number or a parameter name);
    the period must be an integer number of base steps. Outputs are held between hits.
    kind ``inherited``: stateless; runs at the fastest rate of what drives it.
    """

    kind: str
    period: float | str | None = None

    @staticmethod
    def continuous() -> Rate:
        return Rate("continuous")

    @staticmethod
    def discrete(period: float | str) -> Rate:
        return Rate("discrete", period)

    @staticmethod
    def inherited() -> Rate:
        return Rate("inherited")


class Block:
    """Abstract base of every block type. Subclasses declare the class attributes below."""

    inputs: ClassVar[tuple[In, ...]] = ()
    outputs: ClassVar[tuple[Out, ...]] = ()
    params: ClassVar[tuple[Param, ...]] = ()
    files: ClassVar[tuple[FileParam, ...]] = ()
    """File-valued parameters, read at load time into ``params`` (never kernel arguments)."""
    states: ClassVar[tuple[StateVar, ...]] = ()
    rate: ClassVar[Rate] = Rate.inherited()
    noise: ClassVar[int | str] = 0
    """Standard-normal draws per scenario per update: an int or ``"param:<name>"`` (the size
    of that parameter's value). Random blocks only."""
    compiled: ClassVar[bool] = True
    """False when the kernels are not numba-compatible (forces the interpreted backend)."""
    vectorized: ClassVar[bool] = True
    """True when the kernels are elementwise, so one call can serve the whole batch."""
    pointwise: ClassVar[bool] = False
    """True for a stateless block whose output element i is its output kernel applied to
    element i of every vector input (Gain, Sum, Saturation): the compiled loop then calls
    it on floats, element by element, and allocates no array per call."""

    InputTuple: ClassVar[type]
    ParamTuple: ClassVar[type]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # Kernel argument types: plain namedtuples, which numba also accepts.
        cls.InputTuple = namedtuple(f"{cls.__name__}Inputs", [i.name for i in cls.inputs])
        cls.ParamTuple = namedtuple(f"{cls.__name__}Params", [q.name for q in cls.params])

    # ----- kernels (pure; overridden by concrete blocks) -----
    @staticmethod
    def output(t, x, u, p):  # pragma: no cover - abstract
        raise NotImplementedError

    @staticmethod
    def derivative(t, x, u, p):  # pragma: no cover - abstract
        raise NotImplementedError

    @staticmethod
    def update(t, x, u, p, w):  # pragma: no cover - abstract
        raise NotImplementedError

    # ----- declarations helpers (class-level, no run-time values) -----
    @classmethod
    def param(cls, name: str) -> Param:
        for q in cls.params:
            if q.name == name:
                return q
        raise KeyError(name)

    @classmethod
    def check_values(cls, values: dict[str, Any]) -> str | None:
        """A complaint about a *combination* of resolved, unbatched parameter values, or None.

        Per-parameter bounds live on :class:`Param`; this hook is for checks that span
        parameters (``lower <= upper``, matrix dimensions). Parameter resolution raises
        the complaint as a ``ParamError``.
        """
        return None

    @classmethod
    def check_run(cls, values: dict[str, Any], duration_s: float) -> str | None:
        """A complaint about these (unbatched) parameter values for a run of ``duration_s``
        seconds, or None (FromRecords: enough recorded rows). Checked before the run."""
        return None

    @classmethod
    def feedthrough_for(cls, values: dict[str, Any]) -> dict[str, tuple[str, ...]]:
        """The inputs each output reads directly, for resolved unbatched parameter values.

        Defaults to the static declarations (:func:`depends`). A block whose feedthrough
        depends on its parameters (StateSpace with D = 0, a strictly proper
        TransferFunction) narrows it here, so that a feedback loop through it is not taken
        for an algebraic loop. It may narrow the declarations, never widen them.
        """
        return {o.name: depends(o, cls) for o in cls.outputs}

    @classmethod
    def state_size(cls, values: dict[str, Any]) -> int:
        """Number of state elements for these (unbatched) parameter values."""
        return sum(s.length(values) for s in cls.states)

    @classmethod
    def initial_state(cls, values: dict[str, np.ndarray], batch: int) -> np.ndarray:
        """Initial state (B, nx) from batched parameter arrays ``values`` (name -> (B, ...))."""
        cols = []
        for s in cls.states:
            v = values[s.initial] if isinstance(s.initial, str) else np.full(batch, s.initial)
            size = s.length(values) // (batch if isinstance(s.size, str) else 1)
            cols.append(np.broadcast_to(np.asarray(v, float).reshape(batch, -1), (batch, size)))
        if not cols:
            return np.zeros((batch, 0))
        return np.concatenate(cols, axis=1).astype(np.float64)

    @classmethod
    def noise_size(cls, values: dict[str, Any]) -> int:
        """Number of standard-normal draws per update for these parameter values."""
        if isinstance(cls.noise, str):
            return int(np.size(values[cls.noise.partition(":")[2]]))
        return int(cls.noise)

    @classmethod
    def period_s(cls, values: dict[str, Any]) -> float | None:
        """The discrete period in seconds, or None for non-discrete blocks."""
        if cls.rate.kind != "discrete":
            return None
        per = cls.rate.period
        return float(values[per]) if isinstance(per, str) else float(per)


def depends(out: Out, block: type[Block]) -> tuple[str, ...]:
    """The inputs an output reads directly (resolving the conservative default)."""
    if out.depends_on is None:
        return tuple(i.name for i in block.inputs)
    return out.depends_on


DOC_SECTIONS = ("Ports", "State", "Parameters", "Rate", "Feedthrough", "Example")
"""Sections every block docstring must have (checked by tests/test_meta.py)."""
