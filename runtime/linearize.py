"""Linearisation of a diagram's continuous dynamics at an operating point (python-control).

``linear_model(plan, inputs, outputs, at_s)`` runs the interpreter (the scheduler's own
kernels, runtime/scheduler.py) to t = ``at_s``, freezes time there and differentiates the
flattened diagram numerically (central differences) with respect to

* its continuous states x (every integrated block's, in plan order): A = ∂ẋ/∂x, C = ∂y/∂x;
* the inputs u, each a leaf input port (``error.a``: added to what that port reads) or a
  signal (``pid.command``, a leaf output or a logged key: added to it wherever it is read):
  B = ∂ẋ/∂u, D = ∂y/∂u;

measuring the outputs y, each a leaf output port or a logged key (``body.angle``,
``wheel.torque``). Random draws are zero at the operating point. python-control allows no
'.' in a signal name: the model's signals and states are named ``error:a``, ``body:angle``,
``wheel/rotor:speed``.

Discrete blocks **[R]**: the continuous dynamics is what is linearised, so each stateful
discrete block stands at its steady state for the inputs it reads (its update iterated to
the fixed point x = f(x, u), all such blocks together; its DC gain: the motor driver's
exact-ZOH current lag, 2000 rad/s, becomes the static gain G_d, as in the PID design
model, acsflow/design_pid.py). A discrete block whose update has no fixed point (a counter,
an accumulator) is held at its operating-point state and named in ``held``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from acsflow.runtime import calls
from acsflow.runtime.graph import Plan
from acsflow.runtime.params import suggest
from acsflow.runtime.scheduler import RunState

MAX_PASSES = 200
"""Passes over the schedule to settle the discrete blocks (a fixed point of their updates)."""
SETTLED = 1e-13
"""Relative change of every discrete state below which it is settled."""
REL_STEP = 1e-6
"""Central-difference step, relative to the value (absolute below 1)."""


class LinearizeError(ValueError):
    """A bad input or output name, or a plan that cannot be linearised (one line)."""


@dataclass
class Linear:
    """The linear model (``sys``: a control.StateSpace) and how it was obtained."""

    sys: object
    at_s: float
    held: list[str]  # discrete blocks without a fixed point, held at the operating point
    units: dict[str, str | None]  # of the inputs and outputs, by name


class _Point(RunState):
    """The run state with additive perturbations on input ports and on signals."""

    def __init__(self, plan: Plan):
        super().__init__(plan)
        self.du: dict[tuple[int, int], np.ndarray] = {}  # (node, input position) -> added
        self.dy: dict[tuple[int, int], np.ndarray] = {}  # (node, output position) -> added

    def inputs(self, n) -> list:
        got = super().inputs(n)
        for (i, j), d in self.du.items():
            if i == n.index:
                got[j] = got[j] + d
        return got

    def evaluate(self, n, t: float) -> None:
        super().evaluate(n, t)
        for (i, k), d in self.dy.items():
            if i == n.index:
                self.outs[i][k] = self.outs[i][k] + d

    def settle(self, t: float, steady: list) -> set[int]:
        """Iterate the ``steady`` discrete blocks' updates (noise-free) together with every
        output until neither their states nor any signal changes (a fixed point); the
        indices of those blocks still moving after MAX_PASSES."""
        steady_ix = {n.index for n in steady}
        moving = set(steady_ix)
        for _ in range(MAX_PASSES):
            moving, signals = set(), False
            for n in self.calls:
                i = n.index
                if i in steady_ix:
                    w = np.zeros((n.noise, 1))
                    new = calls.update(n, t, self.xs[i], self.inputs(n), self.params[i], w, 1)
                    if _changed(new, self.xs[i]):
                        moving.add(i)
                    self.xs[i] = np.array(new, dtype=np.float64)
                before = self.outs[i]
                self.evaluate(n, t)
                signals = signals or any(_changed(y, x) for y, x in zip(self.outs[i], before,
                                                                         strict=True))
            if not moving and not signals:
                break
        return moving


def _changed(new, old) -> bool:
    """Does ``new`` differ from ``old`` by more than SETTLED (relative)?"""
    new, old = np.asarray(new), np.asarray(old)
    return bool(np.any(np.abs(new - old) > SETTLED * (1.0 + np.abs(old))))


def _port(plan: Plan, name: str, side: str) -> tuple[str, int, int, tuple[int, ...],
                                                     str | None]:
    """``name`` as ("in", node, input position, shape, unit) or ("out", node, output
    position, shape, unit); LinearizeError naming the choices otherwise."""
    logged = {s.key: s for s in plan.logged}
    path, _, port = name.rpartition(".")
    nodes = {n.path: n for n in plan.nodes}
    node = nodes.get(path)
    if side == "in" and node is not None and port in [p.name for p in node.block.inputs]:
        j = [p.name for p in node.block.inputs].index(port)
        src, k = node.inputs[j]
        return "in", node.index, j, plan.nodes[src].output_shapes[k], \
            plan.nodes[src].output_units[k]
    if node is not None and port in [o.name for o in node.block.outputs]:
        k = [o.name for o in node.block.outputs].index(port)
        return "out", node.index, k, node.output_shapes[k], node.output_units[k]
    if name in logged:
        s = logged[name]
        return "out", s.node, s.output, s.shape, s.unit
    what = "a leaf block's input or output port, or a logged signal" if side == "in" \
        else "a leaf block's output port or a logged signal"
    known = [*logged, *(f"{n.path}.{o.name}" for n in plan.nodes for o in n.block.outputs)]
    if side == "in":
        known += [f"{n.path}.{i.name}" for n in plan.nodes for i in n.block.inputs]
    return_hint = suggest(name, known)
    raise LinearizeError(f"--{side}puts {name!r}: not {what}{return_hint}"
                         + ("" if return_hint or node is not None else
                            " (a subsystem's port: name the leaf port inside, e.g. "
                            "wheel/motor.command)"))


def _names(name: str, shape: tuple[int, ...]) -> list[str]:
    """python-control signal names (no '.' allowed there: ``body.angle`` is ``body:angle``),
    one per element (``[i]``)."""
    name = name.replace(".", ":")
    size = int(np.prod(shape))
    return [name] if shape == () else [f"{name}[{i}]" for i in range(size)]


def linear_model(plan: Plan, inputs: list[str], outputs: list[str],
                 at_s: float = 0.0) -> Linear:
    """The linearisation of ``plan``'s continuous dynamics at t = ``at_s`` (module doc)."""
    import control as ct

    if plan.batch != 1:
        raise LinearizeError(f"linearize takes one scenario, the plan has {plan.batch}")
    if not inputs or not outputs:
        raise LinearizeError("name at least one input and one output")
    ins = [_port(plan, name, "in") for name in inputs]
    outs = [_port(plan, name, "out") for name in outputs]
    ticks = int(round(at_s / plan.dt))
    if not 0 <= ticks <= plan.n_steps:
        raise LinearizeError(f"--at {at_s:g} s is outside the run (0-{plan.n_steps * plan.dt:g} s)")
    state = _Point(plan)
    for k in range(ticks):  # the interpreter's tick (runtime/scheduler.py)
        t = k * plan.dt
        state.outputs(t, k)
        state.updates(t, k)
        state.integrate(t, plan.dt)
    t = ticks * plan.dt
    state.outputs(t, ticks)
    discrete = [n for n in plan.nodes if n.block.rate.kind == "discrete" and n.x0.shape[1]]
    point = {n.index: state.xs[n.index].copy() for n in discrete}
    held_ix = state.settle(t, discrete)
    steady = [n for n in discrete if n.index not in held_ix]
    if held_ix:  # settle again from the operating point, the moving ones held there
        for n in discrete:
            state.xs[n.index] = point[n.index].copy()
        state.settle(t, steady)
    xd = {n.index: state.xs[n.index].copy() for n in discrete}
    integrated = state.integrated
    sizes = [state.xs[n.index].shape[0] for n in integrated]
    x0 = np.concatenate([state.xs[n.index][:, 0] for n in integrated]) if integrated \
        else np.zeros(0)

    def evaluate(x, du=None):
        for n in discrete:
            state.xs[n.index] = xd[n.index].copy()
        start = 0
        for n, size in zip(integrated, sizes, strict=True):
            state.xs[n.index] = x[start:start + size].reshape(size, 1).copy()
            start += size
        state.du, state.dy = {}, {}
        if du is not None:
            target = state.du if du[0][0] == "in" else state.dy
            _, i, j, shape, _ = du[0]
            target[(i, j)] = du[1].reshape(*shape, 1)
        state.settle(t, steady)
        dx = [calls.derivative(n, t, state.xs[n.index], state.inputs(n), state.params[n.index],
                               1)[:, 0] for n in integrated]
        y = [np.asarray(state.outs[i][k])[..., 0].ravel() for _, i, k, _, _ in outs]
        return (np.concatenate(dx) if dx else np.zeros(0)), np.concatenate(y)

    def step(v):
        return REL_STEP * np.maximum(1.0, np.abs(v))

    nx, ny = x0.size, sum(int(np.prod(o[3])) for o in outs)
    a, c = np.zeros((nx, nx)), np.zeros((ny, nx))
    h = step(x0)
    for i in range(nx):
        e = np.zeros(nx)
        e[i] = h[i]
        (fp, yp), (fm, ym) = evaluate(x0 + e), evaluate(x0 - e)
        a[:, i], c[:, i] = (fp - fm) / (2 * h[i]), (yp - ym) / (2 * h[i])
    b_cols, d_cols = [], []
    for port in ins:
        shape = port[3]
        size = int(np.prod(shape))
        src_kind, i, j = port[0], port[1], port[2]
        base = np.asarray(state.outs[plan.nodes[i].inputs[j][0]][plan.nodes[i].inputs[j][1]]
                          if src_kind == "in" else state.outs[i][j])[..., 0].ravel()
        hu = step(base)
        for m in range(size):
            d = np.zeros(size)
            d[m] = hu[m]
            (fp, yp), (fm, ym) = evaluate(x0, (port, d)), evaluate(x0, (port, -d))
            b_cols.append((fp - fm) / (2 * hu[m]))
            d_cols.append((yp - ym) / (2 * hu[m]))
    evaluate(x0)  # leave the state at the operating point
    b, d = np.column_stack(b_cols), np.column_stack(d_cols)
    state_names = [x for n, size in zip(integrated, sizes, strict=True)
                   for x in _state_names(n, size)]
    in_names = [x for name, p in zip(inputs, ins, strict=True) for x in _names(name, p[3])]
    out_names = [x for name, p in zip(outputs, outs, strict=True) for x in _names(name, p[3])]
    sys = ct.ss(a, b, c, d, inputs=in_names, outputs=out_names, states=state_names,
                name=plan.diagram.name)
    units = {**{n: p[4] for n, p in zip(inputs, ins, strict=True)},
             **{n: p[4] for n, p in zip(outputs, outs, strict=True)}}
    held = [plan.nodes[i].path for i in sorted(held_ix)]
    return Linear(sys, t, held, units)


def _state_names(node, size: int) -> list[str]:
    """``path.state`` per state element (``[i]`` inside a vector state; ``path.x[i]`` when
    the declarations do not account for every element)."""
    states = node.block.states
    if len(states) == 1:
        return _names(f"{node.path}.{states[0].name}", () if size == 1 else (size,))
    if all(isinstance(s.size, int) for s in states) and sum(s.size for s in states) == size:
        return [x for s in states
                for x in _names(f"{node.path}.{s.name}", () if s.size == 1 else (s.size,))]
    return _names(f"{node.path}.x", (size,))


def linearize(plan: Plan, inputs: list[str], outputs: list[str], at_s: float = 0.0):
    """The control.StateSpace of :func:`linear_model`."""
    return linear_model(plan, inputs, outputs, at_s).sys
