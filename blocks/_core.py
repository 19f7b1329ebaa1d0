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
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

REQUIRED = object()
"""Sentinel default of a parameter that has no default."""


@dataclass(frozen=True)
class Like:
    """The shape of another input of the block (``Like("u")`` on ``u`` itself: any shape,
    the driver's)."""

    input: str

    def of(self, values: dict[str, Any], inputs: dict[str, tuple]) -> tuple | None:
        return inputs.get(self.input)

    def __str__(self) -> str:
        return f"like {self.input}"


@dataclass(frozen=True)
class ShapeOf:
    """The shape of a parameter's value (``ShapeOf("x0")``: () for a number)."""

    param: str

    def of(self, values: dict[str, Any], inputs: dict[str, tuple]) -> tuple:
        return tuple(np.shape(values[self.param]))

    def __str__(self) -> str:
        return f"shape of {self.param}"


@dataclass(frozen=True)
class RowsOf:
    """A vector as long as a matrix parameter has rows, ``(shape[0],)``; a parameter of
    fewer than two dimensions is one row, so the port is a scalar (StateSpace's flat C)."""

    param: str
    axis: ClassVar[int] = 0
    word: ClassVar[str] = "rows"

    def of(self, values: dict[str, Any], inputs: dict[str, tuple]) -> tuple:
        dims = np.shape(values[self.param])
        return (dims[self.axis],) if len(dims) >= 2 else ()

    def __str__(self) -> str:
        return f"{self.word} of {self.param}"


@dataclass(frozen=True)
class ColsOf(RowsOf):
    """A vector as long as a matrix parameter has columns, ``(shape[1],)``; a parameter of
    fewer than two dimensions is one column, so the port is a scalar (StateSpace's flat B)."""

    axis: ClassVar[int] = 1
    word: ClassVar[str] = "columns"


SPECS = (Like, ShapeOf, RowsOf, ColsOf)
"""The shape specs a declaration may use besides a tuple of ints."""


def check_shape(spec: Any, what: str, specs: tuple = SPECS) -> None:
    """Raise a one-line TypeError unless ``spec`` is a tuple of ints >= 0 or one of ``specs``."""
    if isinstance(spec, specs):
        return
    if isinstance(spec, tuple) and all(isinstance(n, int) and n >= 0 for n in spec):
        return
    names = " or ".join(["a tuple of ints", *(f"{c.__name__}(...)" for c in specs)])
    raise TypeError(f"{what}: shape {spec!r} is not {names}")


@dataclass(frozen=True)
class In:
    """An input port.

    ``shape``: a tuple of ints or a spec: ``Like("a")`` (another input's shape),
    ``ShapeOf("x0")`` (a parameter's), ``RowsOf("C")`` / ``ColsOf("B")`` (a vector as long
    as a matrix parameter's rows / columns). The kernel gets a float for a port of shape ()
    and an array of the port's shape otherwise. ``unit`` None accepts any unit;
    ``"like:<input>"`` requires that input's unit (runtime/units.py checks units with pint).
    """

    name: str
    shape: tuple[int, ...] | Like | ShapeOf | RowsOf | ColsOf = ()
    unit: str | None = None
    dtype: str = "float64"
    doc: str = ""

    def __post_init__(self) -> None:
        check_shape(self.shape, f"input {self.name!r}")


@dataclass(frozen=True)
class Out:
    """An output port (``shape`` as for :class:`In`).

    ``depends_on``: the inputs this output reads directly (feedthrough). None, the
    default, means *all* inputs (conservative, as in Drake); ``()`` means state/time only.
    ``unit`` may be ``"like:<input>"`` to pass an input's unit through, or ``"of:<expr>"``
    to derive it from inputs and parameters (``"of:u*k"``; runtime/units.py).
    """

    name: str
    shape: tuple[int, ...] | Like | ShapeOf | RowsOf | ColsOf = ()
    unit: str | None = None
    dtype: str = "float64"
    depends_on: tuple[str, ...] | None = None
    doc: str = ""

    def __post_init__(self) -> None:
        check_shape(self.shape, f"output {self.name!r}")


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

    def bounds(self) -> list[str]:
        """The bounds (and ``static``) as the docs print them: ``[">= 0", "< 1"]``."""
        text = []
        if self.low is not None:
            text.append(f"{'>' if self.low_open else '>='} {self.low:g}")
        if self.high is not None:
            text.append(f"{'<' if self.high_open else '<='} {self.high:g}")
        return text + (["static"] if self.static else [])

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


class RowsParam(Param):
    """An array parameter read as rows of three numbers [onset_min, removal_min, value]
    (fault lists: its size must be a multiple of 3)."""

    def check(self, value):
        problem = super().check(value)
        if problem:
            return problem
        if np.size(value) % 3 != 0:
            return f"must be rows of [onset_min, removal_min, value], got {np.size(value)} numbers"
        return None

    def as_array(self, value):
        """Always (rows, 3), so kernels index ``rows[k, 0]`` (an empty list: (0, 3))."""
        return super().as_array(value).reshape(-1, 3)

    def stack(self, rows):
        """Scenarios with different numbers of rows in one batch: the shorter lists end in
        rows that never start (onset and removal +inf), so every fault list may differ."""
        n = max(r.shape[0] for r in rows)
        never = np.array([[np.inf, np.inf, 0.0]])
        return np.stack([np.vstack([r, np.repeat(never, n - r.shape[0], 0)]) for r in rows])


class ListParam(Param):
    """An array parameter that is a flat list of numbers (a single number: a list of one).
    Lists of different lengths batch with ``fill`` appended to the shorter ones."""

    fill = 0.0

    def as_array(self, value):
        return super().as_array(value).reshape(-1)

    def stack(self, rows):
        n = max(r.size for r in rows)
        return np.stack([np.concatenate([r, np.full(n - r.size, self.fill)]) for r in rows])


class TimesParam(ListParam):
    """A list of switching times [min]; padded with +inf, times that never come."""

    fill = np.inf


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
    """One named block of elements of the block's state vector.

    ``size``: an int, or a function of the block's parameters ``p`` (one scenario's
    ParamTuple, as kernels see it: floats for numbers, arrays otherwise) giving the
    number of elements (a buffer as long as ``p.window``); it must give one size for the
    whole batch. Or ``shape`` instead of ``size``: a tuple or ``ShapeOf(param)``; when it
    is the block's only state the kernels see ``x`` in that shape (a float for shape ()),
    as they see ports, so an Integrator is ``return u.u`` and ``return (x,)``. Otherwise
    ``x`` is the flat (nx,) vector of every state in declared order.

    ``initial``: a number, a parameter name (its value, broadcast to the size), or a
    function of ``p`` giving the initial value (a number or size elements).
    """

    name: str
    unit: str = "1"
    initial: float | str | Callable[[Any], Any] = 0.0
    size: int | Callable[[Any], int] = 1
    shape: tuple[int, ...] | ShapeOf | None = None
    doc: str = ""

    def __post_init__(self) -> None:
        if self.shape is not None:
            check_shape(self.shape, f"state {self.name!r}", (ShapeOf,))
            if self.size != 1:
                raise TypeError(f"state {self.name!r}: give size or shape, not both")
        elif not (callable(self.size) or (isinstance(self.size, int) and self.size >= 0)):
            raise TypeError(f"state {self.name!r}: size {self.size!r} is not an int >= 0 or "
                            "a function of the parameters (shapes: shape=ShapeOf(...))")
        if not isinstance(self.initial, int | float | str) and not callable(self.initial):
            raise TypeError(f"state {self.name!r}: initial {self.initial!r} is not a number, "
                            "a parameter name or a function of the parameters")

    def length(self, p) -> int:
        """Number of elements for one scenario's parameters ``p`` (a ParamTuple)."""
        if self.shape is None:
            return int(self.size(p)) if callable(self.size) else self.size
        shape = self.shape.of(p._asdict(), {}) if isinstance(self.shape, ShapeOf) else self.shape
        return int(np.prod(shape, dtype=np.int64))

    def describe(self) -> str:
        """The size as the docs print it (``shape of x0``, ``size 4``)."""
        if self.shape is not None:
            return _shape_text(self.shape)
        return "size from the parameters" if callable(self.size) else f"size {self.size}"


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
    noise: ClassVar[int | ShapeOf] = 0
    """Standard-normal draws per scenario per update: an int (the kernel's ``w`` is (n,)) or
    ``ShapeOf(param)``: as many as that parameter's value has elements, and ``w`` has its
    shape (a float for a number). Random blocks only."""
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
        problem = _declaration_problem(cls)
        if problem:
            raise TypeError(f"{cls.__module__}.{cls.__name__}: {problem}")
        cls.__doc__ = _with_declared_doc(cls.__doc__, cls)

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
        p = cls.scenario_params(values)
        return sum(s.length(p) for s in cls.states)

    @classmethod
    def initial_state(cls, values: dict[str, np.ndarray], batch: int) -> np.ndarray:
        """Initial state (B, nx) from batched parameter arrays ``values`` (name -> (B, ...)),
        from the StateVars' sizes and initial values."""
        if not cls.states:
            return np.zeros((batch, 0))
        rows = [cls.ParamTuple(*[_plain(values[q.name][b]) for q in cls.params])
                for b in range(batch)] if _per_scenario(cls.states) else []
        cols = []
        for s in cls.states:
            if rows:
                sizes = {s.length(p) for p in rows}
                if len(sizes) > 1:
                    raise ValueError(f"{cls.__name__}: state {s.name!r} has sizes "
                                     f"{sorted(sizes)} across the batch; its parameters "
                                     "must give one size for every scenario")
                size = sizes.pop() if sizes else 0
            else:
                size = s.length(cls.ParamTuple(*[_plain(values[q.name][0]) for q in cls.params])
                                ) if batch else 0
            if callable(s.initial):
                v = np.stack([np.broadcast_to(np.asarray(s.initial(p), float).reshape(-1), (size,))
                              for p in rows]) if rows else np.zeros((0, size))
            else:
                v = values[s.initial] if isinstance(s.initial, str) else np.full(batch, s.initial)
            cols.append(np.broadcast_to(np.asarray(v, float).reshape(batch, -1), (batch, size)))
        return np.concatenate(cols, axis=1).astype(np.float64)

    @classmethod
    def scenario_params(cls, values: dict[str, Any]) -> Any:
        """The ParamTuple of one scenario's resolved values, as kernels see it."""
        return cls.ParamTuple(*[_plain(q.as_array(values[q.name])) for q in cls.params])

    @classmethod
    def noise_size(cls, values: dict[str, Any]) -> int:
        """Number of standard-normal draws per update for these parameter values."""
        if isinstance(cls.noise, ShapeOf):
            return int(np.size(values[cls.noise.param]))
        return int(cls.noise)

    @classmethod
    def period_s(cls, values: dict[str, Any]) -> float | None:
        """The discrete period in seconds, or None for non-discrete blocks."""
        if cls.rate.kind != "discrete":
            return None
        per = cls.rate.period
        return float(values[per]) if isinstance(per, str) else float(per)


def _plain(a: np.ndarray):
    """One scenario's value as kernels see it: a float for a number, an array otherwise."""
    return float(a) if np.ndim(a) == 0 else np.asarray(a, dtype=np.float64)


def _per_scenario(states) -> bool:
    """True when a state's size or initial value is a function of the parameters."""
    return any(callable(s.size) or callable(s.initial) for s in states)


def _declaration_problem(cls: type[Block]) -> str | None:
    """What is wrong with the declarations' references (to inputs, parameters), or None."""
    inputs = {i.name for i in cls.inputs}
    params = {q.name for q in cls.params}
    for port in (*cls.inputs, *cls.outputs):
        spec = port.shape
        if isinstance(spec, Like) and spec.input not in inputs:
            return f"port {port.name!r}: Like({spec.input!r}) names no input"
        if isinstance(spec, ShapeOf | RowsOf | ColsOf) and spec.param not in params:
            return f"port {port.name!r}: {type(spec).__name__}({spec.param!r}) names no parameter"
    for s in cls.states:
        if isinstance(s.shape, ShapeOf) and s.shape.param not in params:
            return f"state {s.name!r}: ShapeOf({s.shape.param!r}) names no parameter"
        if isinstance(s.initial, str) and s.initial not in params:
            return f"state {s.name!r}: initial {s.initial!r} names no parameter"
        if s.shape is not None and len(cls.states) > 1:
            return f"state {s.name!r}: a shaped state must be the block's only state"
    noise = cls.noise
    if isinstance(noise, ShapeOf):
        if noise.param not in params:
            return f"noise: ShapeOf({noise.param!r}) names no parameter"
    elif not (isinstance(noise, int) and noise >= 0):
        return f"noise {noise!r} is not an int >= 0 or ShapeOf(param)"
    period = cls.rate.period
    if isinstance(period, str) and period not in params:
        return f"rate: period {period!r} names no parameter"
    return None


def depends(out: Out, block: type[Block]) -> tuple[str, ...]:
    """The inputs an output reads directly (resolving the conservative default)."""
    if out.depends_on is None:
        return tuple(i.name for i in block.inputs)
    return out.depends_on


DOC_SECTIONS = ("Ports", "State", "Parameters", "Rate", "Feedthrough", "Example")
"""Sections every block docstring must have (checked by tests/test_meta.py)."""

DECLARED_SECTIONS = DOC_SECTIONS[:5]
"""The sections :func:`declared_doc` writes from the declarations."""


def _shape_text(spec) -> str:
    if isinstance(spec, tuple):
        return "scalar" if spec == () else f"shape {spec}"
    return str(spec)


def _unit_text(unit: str | None) -> str:
    return "any unit" if unit is None else f"unit {unit}"


def _param_text(q: Param) -> str:
    bits = [q.kind, "required" if q.default is REQUIRED else f"default {_short(q.default)}",
            f"unit {q.unit}", *q.bounds()]
    return ", ".join(bits) + (f" ({q.doc})" if q.doc else "")


def declared_doc(cls: type[Block]) -> list[str]:
    """The Ports, State, Parameters, Rate and Feedthrough sections of ``cls``'s docstring,
    written from its declarations (numpy style, unindented lines)."""
    def section(title, rows):
        return [title, "-" * len(title), *(rows or ["None."]), ""]

    def shape(i):  # Like(itself): whatever drives it
        return "any shape" if i.shape == Like(i.name) else _shape_text(i.shape)

    ports = [f"{i.name} : in, {shape(i)}, {_unit_text(i.unit)}"
             + (f" ({i.doc})" if i.doc else "") for i in cls.inputs]
    ports += [f"{o.name} : out, {_shape_text(o.shape)}, {_unit_text(o.unit)}"
              + (f" ({o.doc})" if o.doc else "") for o in cls.outputs]
    states = [f"{s.name} : {s.describe()}, unit {s.unit}, initial "
              + ("from the parameters" if callable(s.initial) else str(s.initial))
              + (f" ({s.doc})" if s.doc else "") for s in cls.states]
    params = [f"{q.name} : {_param_text(q)}" for q in cls.params]
    params += [f"{f.name} : file ({f.ext}){f' ({f.doc})' if f.doc else ''}" for f in cls.files]
    r = cls.rate
    rate = {"continuous": "Continuous.", "inherited": "Inherited, the rate of what drives it."
            }.get(r.kind, f"Discrete, every {r.period} s." if not isinstance(r.period, str)
                  else f"Discrete, every ``{r.period}``.")
    if cls.noise:
        n = f"as many as {cls.noise.param} has elements" if isinstance(cls.noise, ShapeOf) \
            else str(cls.noise)
        rate += f" Standard-normal draws per update: {n}."
    feed = [f"{o.name} depends on " + (", ".join(depends(o, cls)) or "no input (state only)")
            for o in cls.outputs]
    if cls.feedthrough_for.__func__ is not Block.feedthrough_for.__func__:
        feed.append("At most: the parameter values may narrow it (see above).")
    return [*section("Ports", ports), *section("State", states),
            *section("Parameters", params), *section("Rate", [rate]),
            *section("Feedthrough", feed)]


def _with_declared_doc(doc: str | None, cls: type[Block]) -> str | None:
    """``doc`` with the generated declaration sections before its Example section, when
    it writes none of them itself (a docstring that writes them keeps its own)."""
    if not doc:
        return doc
    lines = doc.splitlines()
    headers = {ln.strip() for ln, nxt in zip(lines, lines[1:], strict=False)
               if nxt.strip() and set(nxt.strip()) == {"-"}}
    if headers & set(DECLARED_SECTIONS):
        return doc
    at = next((k for k, ln in enumerate(lines) if ln.strip() == "Example"
               and k + 1 < len(lines) and set(lines[k + 1].strip()) == {"-"}), len(lines))
    body = [ln for ln in lines[1:] if ln.strip()]
    pad = min((len(ln) - len(ln.lstrip()) for ln in body), default=4)
    new = [(" " * pad + ln) if ln else "" for ln in declared_doc(cls)]
    return "\n".join(lines[:at] + new + lines[at:])
