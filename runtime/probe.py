"""Blocks of one's own, checked like the library's: a probe at check time, a name at run time.

* :func:`probe_plan` — before a run (``acsflow check``, ``run``, ``graph``), each block
  whose class lives outside acsflow has its kernels called once on zeros of the declared
  shapes, in both calling conventions (the interpreter's: the batch as the last axis, if
  ``vectorized``; the compiled loop's: one scenario, floats for scalar ports), with the
  node's own parameters at t = 0. A kernel that raises, returns something that is not a
  tuple of one value per output port, a value of another shape, a state of another size,
  or an output that changes with an input its ``depends_on`` leaves out (an undeclared
  feedthrough: the algebraic-loop check would miss a loop through it) is one line naming
  the block, its type, the kernel's file:line and the diagram line. Library blocks are
  covered by their unit tests and are not probed. [R] An arithmetic error on zeros
  (``1/u`` with u = 0 in Python floats) is retried on ones before it counts.
* :func:`kernel_failure` — an exception raised inside a kernel during a run, as one line:
  the block (path and type), the module's file:line where it was raised, the simulation
  time t and the message (the driver then keeps the partial results).
"""

from __future__ import annotations

import linecache
import os
import traceback
import warnings

import numpy as np

from acsflow.runtime.calls import batch_last, scenario_shaped, shaped
from acsflow.runtime.errors import Where
from acsflow.runtime.shapes import noise_shape, state_shape

KERNELS = ("output", "derivative", "update")
ARITHMETIC = (ZeroDivisionError, FloatingPointError, OverflowError)


def is_own(block) -> bool:
    """A block class defined outside the acsflow package (``imports:``, ``--blocks``)."""
    return not str(getattr(block, "__module__", "")).startswith("acsflow.")


def kernel_site(block, kernel: str) -> str:
    """``file.py:line`` of the ``def`` of ``block``'s kernel (past its decorators)."""
    code = getattr(getattr(block, kernel, None), "__code__", None)
    if code is None:
        return block.__module__
    line = code.co_firstlineno
    for n in range(line, line + 10):
        if linecache.getline(code.co_filename, n).lstrip().startswith("def "):
            line = n
            break
    return f"{os.path.basename(code.co_filename)}:{line}"


def _message(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


class _Problem(Exception):
    """One probe finding (its text is the line's message)."""


def _call(kernel, args):
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        return kernel(*args)


def _values(got, n: int, what: str, shapes, batched: bool, convention: str) -> list:
    if isinstance(got, np.ndarray) and got.ndim >= 1:
        got = list(got)  # an array of the outputs: iterated as the runtime does
    if not isinstance(got, tuple | list):
        kind = "None (no return?)" if got is None else type(got).__name__
        raise _Problem(f"{what} returned {kind}, not a tuple of {n} value(s) ({convention})")
    if len(got) != n:
        raise _Problem(f"{what} returned {len(got)} value(s) for {n} output port(s) "
                       f"({convention})")
    out = []
    for value, (name, shape) in zip(got, shapes, strict=True):
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise _Problem(f"output {name!r} is {type(value).__name__}, not a number or an "
                           f"array ({convention})") from None
        ok = arr.shape == shape or (batched and arr.shape == (*shape, 1))
        if not ok:
            raise _Problem(f"output {name!r} has shape {arr.shape}, declared {shape} "
                           f"({convention})")
        out.append(arr.reshape(shape) if arr.size == int(np.prod(shape, dtype=int)) else arr)
    return out


def _state(got, nx: int, what: str, convention: str) -> None:
    if got is None:
        raise _Problem(f"{what} returned None, not {nx} state value(s) ({convention})")
    try:
        size = sum(np.size(v) for v in got) if isinstance(got, tuple | list) else np.size(got)
    except TypeError:
        raise _Problem(f"{what} returned {type(got).__name__} ({convention})") from None
    if size != nx:
        raise _Problem(f"{what} returned {size} state value(s), the block has {nx} "
                       f"({convention})")


class _Probe:
    """The kernels of one node called on zeros (or ones) of its declared shapes."""

    def __init__(self, plan, node):
        self.node, self.block = node, node.block
        self.in_names = [i.name for i in self.block.inputs]
        self.in_shapes = [tuple(plan.nodes[s].output_shapes[o]) for s, o in node.inputs]
        self.out_names = [o.name for o in self.block.outputs]
        self.nx = int(node.x0.shape[1]) if node.x0.ndim == 2 else 0
        self.params = [np.asarray(node.arrays[q.name])[:1] for q in self.block.params]
        self.x_shape = state_shape(self.block, node.values)  # the kernels' views
        self.w_shape = noise_shape(self.block, node.values)

    def args(self, fill: float, batched: bool, change: int | None = None):
        """(x, u, p) in a calling convention; input ``change`` holds 1 instead of ``fill``."""
        ins = []
        for i, shape in enumerate(self.in_shapes):
            v = 1.0 if i == change else fill
            if batched:
                ins.append(np.full((*shape, 1), v))
            else:
                ins.append(np.full(shape, v) if shape else float(v))
        x = np.full((self.nx, 1), 0.0)
        if batched:
            x = shaped(x, self.x_shape)
            p = [batch_last(a) for a in self.params]
        else:
            x = scenario_shaped(x, 0, self.x_shape)
            p = [a[0] if a.ndim > 1 else float(a[0]) for a in self.params]
        return x, self.block.InputTuple(*ins), self.block.ParamTuple(*p)

    def outputs(self, fill: float, batched: bool, change: int | None = None) -> list:
        x, u, p = self.args(fill, batched, change)
        got = _call(self.block.output, (0.0, x, u, p))
        shapes = list(zip(self.out_names, [tuple(s) for s in self.node.output_shapes],
                          strict=True))
        return _values(got, len(self.out_names), "output", shapes, batched,
                       self.convention(batched))

    @staticmethod
    def convention(batched: bool) -> str:
        return "batched call, interpreter" if batched else "one scenario, compiled loop"

    def run(self, fill: float) -> None:
        conventions = [True, False] if self.block.vectorized else [False]
        for batched in conventions:
            base = self.outputs(fill, batched)
            self.feedthrough(fill, batched, base)
            x, u, p = self.args(fill, batched)
            if self.node.stateful and self.nx:
                if self.node.kind == "discrete":
                    w = np.zeros((self.node.noise, 1))
                    w = shaped(w, self.w_shape) if batched else scenario_shaped(w, 0, self.w_shape)
                    got = _call(self.block.update, (0.0, x, u, p, w))
                    _state(got, self.nx, "update", self.convention(batched))
                else:
                    got = _call(self.block.derivative, (0.0, x, u, p))
                    _state(got, self.nx, "derivative", self.convention(batched))

    def feedthrough(self, fill: float, batched: bool, base: list) -> None:
        declared = self.block.feedthrough_for(self.node.values)
        for k, name in enumerate(self.out_names):
            reads = set(declared.get(name, ()))
            for i, inp in enumerate(self.in_names):
                if inp in reads:
                    continue
                changed = self.outputs(fill, batched, change=i)[k]
                if not np.array_equal(changed, base[k], equal_nan=True):
                    raise _Problem(f"output {name!r} reads input {inp!r}, which its "
                                   "depends_on leaves out (an undeclared feedthrough: a loop "
                                   "through it would not be seen as algebraic)")


def probe_node(plan, node) -> str | None:
    """The one-line problem of ``node``'s kernels, or None."""
    probe = _Probe(plan, node)
    for fill in (0.0, 1.0):
        try:
            probe.run(fill)
            return None
        except _Problem as exc:
            return str(exc)
        except ARITHMETIC as exc:
            if fill == 1.0:
                return _raised(exc, node.block)
        except Exception as exc:  # noqa: BLE001 - whatever a user's kernel raises: one line
            return _raised(exc, node.block)
    return None


def _raised(exc: BaseException, block) -> str:
    frame = _innermost_own_frame(exc, block)
    at = f" at {frame}" if frame else ""
    return f"raised {type(exc).__name__}{at} when called on zeros: {_message(exc)}"


def _innermost_own_frame(exc: BaseException, block) -> str | None:
    """``file:line`` of the innermost frame in ``block``'s module file."""
    files = {getattr(getattr(block, k, None), "__code__", None) for k in KERNELS}
    names = {c.co_filename for c in files if c is not None}
    for fr in reversed(traceback.extract_tb(exc.__traceback__)):
        if fr.filename in names:
            return f"{os.path.basename(fr.filename)}:{fr.lineno}"
    return None


def probe_plan(plan) -> list[tuple[Where, str]]:
    """The problems of every own block of ``plan`` (one per block type and diagram line)."""
    problems, seen = [], set()
    for node in plan.nodes:
        if not is_own(node.block):
            continue
        leaf = plan.diagram.nodes.get(node.path)
        where = leaf.where if leaf is not None else Where(plan.diagram.file, None, node.path)
        key = (node.block, str(where))
        if key in seen:
            continue
        seen.add(key)
        problem = probe_node(plan, node)
        if problem:
            problems.append((where, f"block {node.path} ({node.block.__name__}, "
                                    f"{kernel_site(node.block, 'output')}): {problem}"))
    return problems


def kernel_failure(exc: BaseException, plan, t_fallback: float) -> str | None:
    """One line for an exception raised inside a block's kernel during a run (block, type,
    module file:line, t), or None when no kernel frame is in its traceback."""
    kernels = {}
    for node in plan.nodes:
        for k in KERNELS:
            code = getattr(getattr(node.block, k, None), "__code__", None)
            if code is not None:
                kernels.setdefault(code, []).append(node)
    tb, found, path = exc.__traceback__, None, None
    while tb is not None:
        frame = tb.tb_frame
        node = frame.f_locals.get("node")
        if getattr(node, "path", None) is not None and getattr(node, "block", None):
            path = node  # the interpreter's calls.py holds the node being called
        if frame.f_code in kernels:
            found = (frame, kernels[frame.f_code])
        tb = tb.tb_next
    if found is None:
        return None
    frame, nodes = found
    if path is not None and path in nodes:
        nodes = [path]
    block = nodes[0].block
    who = (f"block {nodes[0].path}" if len(nodes) == 1 else
           f"one of the {len(nodes)} blocks of type {block.__name__} "
           f"({', '.join(n.path for n in nodes[:3])}{', ...' if len(nodes) > 3 else ''})")
    t = frame.f_locals.get("t", t_fallback)
    try:
        t = float(np.ravel(t)[0])
    except (TypeError, ValueError, IndexError):
        t = t_fallback
    at = _innermost_own_frame(exc, block) or kernel_site(block, frame.f_code.co_name)
    return (f"{who} ({block.__name__}, {at}) raised {type(exc).__name__} at t = {t:g} s: "
            f"{_message(exc)}")
