"""Resolution of a flat diagram with networkx: the checks, the execution order, the rates.

Checklist, every problem collected before raising (each names file, line and key):
  1. every input driven exactly once;
  2. shapes, dtypes and units agree on every wire (``like:`` ports inherit; units are
     compared and combined with pint, runtime/units.py);
  3. rates: discrete periods are whole numbers of base steps, inherited blocks take the
     fastest rate of what drives them (non-harmonic discrete periods are a mismatch);
  4. no algebraic loop: no cycle through direct-feedthrough ports (printed hop by hop);
  5. a deterministic call schedule (a topological sort of the block graph that stays in one
     subsystem instance while it can, then takes the first block by name).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import networkx as nx
import numpy as np

from acsflow.blocks._core import Block
from acsflow.runtime.errors import ErrorCollector, Where
from acsflow.runtime.loader import FlatDiagram, PortRef
from acsflow.runtime.params import ParamError, batch_params
from acsflow.runtime.shapes import declared_shape
from acsflow.runtime.units import output_unit, relative_factors, same

CONTINUOUS = "continuous"
DISCRETE = "discrete"


@dataclass(frozen=True)
class Node:
    """A leaf block ready to run: batched parameters, wiring by index, rate in ticks."""

    index: int
    path: str
    block: type[Block]
    params: Any  # the block's ParamTuple of (B, ...) arrays
    arrays: dict[str, np.ndarray]
    values: dict[str, Any]  # scenario 0's parameter values (for shapes)
    inputs: tuple[tuple[int, int], ...]  # per input port: (source node index, output index)
    kind: str  # CONTINUOUS or DISCRETE (inherited blocks resolved)
    every: int  # ticks between hits for DISCRETE, 1 otherwise
    stateful: bool  # has a continuous state (CONTINUOUS) or a discrete update (DISCRETE)
    x0: np.ndarray  # (B, nx)
    noise: int
    output_shapes: tuple[tuple[int, ...], ...]
    output_units: tuple[str | None, ...]


@dataclass(frozen=True)
class LoggedSignal:
    key: str
    node: int
    output: int
    shape: tuple[int, ...]
    unit: str | None


@dataclass(frozen=True)
class Plan:
    """The resolved diagram: what a scheduler (interpreted or compiled) executes."""

    diagram: FlatDiagram
    nodes: tuple[Node, ...]  # by first call; Node.index is the position
    schedule: tuple[int, ...]  # node indices in call order (a node may appear twice)
    dt: float
    n_steps: int
    log_every: int
    logged: tuple[LoggedSignal, ...]

    @property
    def batch(self) -> int:
        return self.diagram.batch

    def node(self, path: str) -> Node:
        for n in self.nodes:
            if n.path == path:
                return n
        raise KeyError(path)

    def describe(self) -> str:
        """Execution order and rates, one block per line (``acsflow check``)."""
        lines = [f"{self.diagram.name}: {len(self.nodes)} blocks, dt = {self.dt:g} s, "
                 f"{self.n_steps} steps, batch {self.batch}"]
        for n in self.nodes:
            calls = self.schedule.count(n.index)
            rate = (f"discrete every {n.every} steps ({n.every * self.dt:g} s)"
                    if n.kind == DISCRETE else "continuous")
            lines.append(f"  {n.index:3d}  {n.path:<28s} {n.block.__name__:<20s} {rate}"
                         + (f", called {calls}x per step" if calls > 1 else ""))
        return "\n".join(lines)

    def connection_table(self) -> str:
        rows = []
        for n in self.nodes:
            for inp, (src, k) in zip(n.block.inputs, n.inputs, strict=True):
                s = self.nodes[src]
                rows.append(f"{s.path}.{s.block.outputs[k].name} -> {n.path}.{inp.name}")
        return "\n".join(rows)


def _is_multiple(period: float, dt: float) -> int | None:
    ratio = period / dt
    if not math.isfinite(ratio):  # a period of 1e308 s: no whole number of steps
        return None
    k = round(ratio)
    return k if k >= 1 and abs(ratio - k) <= 1e-9 * max(1.0, ratio) else None


def feedthrough(node) -> dict[str, tuple[str, ...]]:
    """What each output of a leaf reads directly, for its parameters (all scenarios)."""
    found: dict[str, set[str]] = {o.name: set() for o in node.block.outputs}
    for values in node.params:
        for out, ins in node.block.feedthrough_for(values).items():
            found[out] |= set(ins)
    return {o: tuple(sorted(i)) for o, i in found.items()}


def port_graph(diagram: FlatDiagram) -> nx.DiGraph:
    """Ports as nodes; wires out->in, declared feedthrough in->out (for loop detection)."""
    g = nx.DiGraph()
    for path, node in diagram.nodes.items():
        for out, ins in feedthrough(node).items():
            for i in ins:
                g.add_edge(("in", path, i), ("out", path, out))
    for w in diagram.wires:
        g.add_edge(("out", w.src.path, w.src.port), ("in", w.dst.path, w.dst.port), where=w.where)
    return g


def resolve(diagram: FlatDiagram) -> Plan:
    """Check ``diagram`` and produce its Plan, or raise DiagramError listing every problem.

    The passes, in order (problems of the passes before a ``raise_if_any`` are reported
    together): :func:`connect`, :func:`infer_ports`, :func:`check_wires`,
    :func:`param_factors`, :func:`check_loops`; then the call order (:func:`call_schedule`)
    and :func:`rates`; then :func:`build_nodes`; then :func:`plan`.
    """
    errors = ErrorCollector()
    driver, wire_at = connect(diagram, errors)
    ports = infer_ports(diagram, driver)
    check_wires(diagram, driver, wire_at, ports, errors)
    factors = param_factors(diagram, ports, errors)
    pg = check_loops(diagram, errors)
    errors.raise_if_any()

    schedule_paths = call_schedule(diagram, pg)
    order = list(dict.fromkeys(schedule_paths))
    kind, every = rates(diagram, order, driver, errors)
    errors.raise_if_any()

    built = build_nodes(diagram, order, driver, ports, factors, kind, every, errors)
    errors.raise_if_any()
    return plan(diagram, built, schedule_paths, errors)


def connect(diagram: FlatDiagram, errors: ErrorCollector):
    """Every input driven exactly once: (driver: input -> the output driving it, the wire's
    place in the file per input)."""
    driver: dict[PortRef, PortRef] = {}
    wire_at: dict[PortRef, Where] = {}
    for w in diagram.wires:
        if w.dst in driver:
            errors.add(w.where, f"input {w.dst} is driven twice: by {driver[w.dst]} and by {w.src}")
            continue
        driver[w.dst] = w.src
        wire_at[w.dst] = w.where
    for path, node in diagram.nodes.items():
        for i in node.block.inputs:
            if PortRef(path, i.name) not in driver:
                errors.add(node.where, f"input {path}.{i.name} is not connected")
    return driver, wire_at


@dataclass
class Ports:
    """Shapes and units of every port (None: unknown or any unit)."""

    in_shape: dict[str, dict[str, tuple]]  # block path -> input -> shape
    in_unit: dict[str, dict[str, str | None]]
    out_shape: dict[PortRef, tuple | None]
    out_unit: dict[PortRef, str | None]


def infer_ports(diagram: FlatDiagram, driver: dict[PortRef, PortRef]) -> Ports:
    """Shapes and units by fixed point: ``like:`` ports and outputs inherit from what
    drives them (units combined with pint, runtime/units.py)."""
    nodes = diagram.nodes
    ports = Ports({p: {} for p in nodes}, {p: {} for p in nodes}, {}, {})
    in_shape, in_unit, out_shape, out_unit = (ports.in_shape, ports.in_unit, ports.out_shape,
                                              ports.out_unit)
    for _ in range(len(nodes) + 2):
        changed = False
        for path, node in nodes.items():
            values = node.params[0]
            for i in node.block.inputs:
                shape = declared_shape(i.shape, values, in_shape[path])
                src = driver.get(PortRef(path, i.name))
                if shape is None and src is not None:
                    shape = out_shape.get(src)
                if shape is not None and in_shape[path].get(i.name) != shape:
                    in_shape[path][i.name] = shape
                    changed = True
                fixed = i.unit is not None and not i.unit.startswith("like:")
                unit = i.unit if fixed else (out_unit.get(src) if src else None)
                if in_unit[path].get(i.name) != unit:
                    in_unit[path][i.name] = unit
                    changed = True
            for o in node.block.outputs:
                ref = PortRef(path, o.name)
                shape = declared_shape(o.shape, values, in_shape[path])
                units = {i.name: in_unit[path].get(i.name) for i in node.block.inputs}
                unit = output_unit(o.unit, units, getattr(node, "param_units", {}), node.block)
                if out_shape.get(ref) != shape or out_unit.get(ref) != unit:
                    out_shape[ref], out_unit[ref] = shape, unit
                    changed = True
        if not changed:
            break
    return ports


def check_wires(diagram: FlatDiagram, driver: dict[PortRef, PortRef],
                wire_at: dict[PortRef, Where], ports: Ports, errors: ErrorCollector) -> None:
    """Shapes, dtypes and units agree on every wire."""
    nodes = diagram.nodes
    for dst, src in driver.items():
        node, snode = nodes[dst.path], nodes[src.path]
        i = next(p for p in node.block.inputs if p.name == dst.port)
        o = next(p for p in snode.block.outputs if p.name == src.port)
        want = declared_shape(i.shape, node.params[0], ports.in_shape[dst.path])
        got = ports.out_shape.get(src)
        if got is None:
            errors.add(wire_at[dst], f"cannot infer the shape of {src}")
        elif want is not None and tuple(want) != tuple(got):
            errors.add(wire_at[dst], f"shape mismatch: {src} is {tuple(got)}, "
                                     f"{dst} expects {tuple(want)}")
        if i.dtype != o.dtype:
            errors.add(wire_at[dst], f"dtype mismatch: {src} is {o.dtype}, {dst} expects {i.dtype}")
        su = ports.out_unit.get(src)
        if i.unit is not None and i.unit.startswith("like:"):
            ref = i.unit[5:]
            other = ports.in_unit[dst.path].get(ref)
            if not same(su, other):
                errors.add(wire_at[dst], f"unit mismatch: {src} is in {su}, but "
                                         f"{node.block.__name__} {dst.path!r} needs {dst.port} "
                                         f"in the unit of {ref} ({other})")
        elif not same(su, i.unit):
            errors.add(wire_at[dst], f"unit mismatch: {src} is in {su}, {dst} expects {i.unit}")


def param_factors(diagram: FlatDiagram, ports: Ports,
                  errors: ErrorCollector) -> dict[str, dict[str, float]]:
    """Per block, the factors that bring parameters given in their input's unit
    (Saturation's limits: "3 V") to the unit the input arrives in (units.py)."""
    factors: dict[str, dict[str, float]] = {}
    for path, node in diagram.nodes.items():
        factors[path], bad = relative_factors(node.block, ports.in_unit[path],
                                              getattr(node, "param_units", {}))
        for key, msg in bad.items():
            errors.add(node.param_where.get(key, node.where), msg)
    return factors


def check_loops(diagram: FlatDiagram, errors: ErrorCollector) -> nx.DiGraph:
    """No algebraic loop: no cycle of the port graph (wires and direct feedthrough). A loop
    is one line naming both ports of every hop (``a.y -> b.u -> b.y -> a.u -> a.y``, from
    the first output by name), at the first wire of it. Returns the port graph."""
    pg = port_graph(diagram)
    try:  # the DAG test is several times faster than find_cycle on large diagrams
        cycle = None if nx.is_directed_acyclic_graph(pg) else nx.find_cycle(pg)
    except nx.NetworkXNoCycle:
        cycle = None
    if cycle:
        start = min(range(len(cycle)), key=lambda k: (cycle[k][0][0] != "out", cycle[k][0]))
        cycle = cycle[start:] + cycle[:start]
        hops = [f"{a[1]}.{a[2]}" for a, _ in cycle]
        first = next((pg.edges[e].get("where") for e in cycle if pg.edges[e].get("where")), None)
        errors.add(first or Where(diagram.file, None, "connections"),
                   "algebraic loop: " + " -> ".join(hops + hops[:1])
                   + " (every hop is direct feedthrough; declare depends_on if an output "
                     "does not really read that input, or add a delay/state)")
    return pg


def rates(diagram: FlatDiagram, order: list[str], driver: dict[PortRef, PortRef],
          errors: ErrorCollector) -> tuple[dict[str, str], dict[str, int]]:
    """(kind, every) per block, in execution order so that inherited blocks see their
    drivers' rates: discrete periods are whole numbers of base steps, an inherited block
    takes the fastest rate of what drives it (non-harmonic periods are a mismatch)."""
    nodes, dt = diagram.nodes, diagram.simulation.dt
    kind: dict[str, str] = {}
    every: dict[str, int] = {}
    for _ in range(2):  # inherited blocks fed through state-only edges need a second pass
        for path in order:
            node = nodes[path]
            r = node.block.rate
            if r.kind == "continuous":
                kind[path], every[path] = CONTINUOUS, 1
            elif r.kind == "discrete":
                period = node.block.period_s(node.params[0])
                k = _is_multiple(period, dt)
                if k is None:
                    key = r.period if isinstance(r.period, str) else ""
                    errors.add(node.param_where.get(key, node.where),
                               f"rate mismatch: {path} has period {period:g} s, not a whole "
                               f"number of base steps dt = {dt:g} s")
                    k = 1
                kind[path], every[path] = DISCRETE, k
            else:
                srcs = [driver[PortRef(path, i.name)].path for i in node.block.inputs]
                known = [s for s in srcs if s in kind]
                if not srcs or any(kind[s] == CONTINUOUS for s in known) or len(known) < len(srcs):
                    kind[path], every[path] = CONTINUOUS, 1
                else:
                    periods = sorted({every[s] for s in known})
                    if any(p % periods[0] for p in periods):
                        errors.add(node.where, f"rate mismatch: {path} is driven at periods "
                                               f"{[p * dt for p in periods]} s that are not "
                                               "multiples of one another")
                    kind[path], every[path] = DISCRETE, periods[0]
    return kind, every


def build_nodes(diagram: FlatDiagram, order: list[str], driver: dict[PortRef, PortRef],
                ports: Ports, factors: dict[str, dict[str, float]], kind: dict[str, str],
                every: dict[str, int], errors: ErrorCollector) -> list[Node]:
    """The Nodes in call order: batched parameters (scaled by ``factors``), inputs by
    index, finite initial states."""
    nodes = diagram.nodes
    index = {p: k for k, p in enumerate(order)}
    built = []
    for path in order:
        node = nodes[path]
        try:
            scaled = [{**v, **{k: np.asarray(v[k]) * f for k, f in factors[path].items()}}
                      for v in node.params] if factors[path] else node.params
            params, arrays = batch_params(node.block, scaled)
        except ParamError as exc:
            errors.add(node.where, str(exc))
            continue
        batch = len(node.params)
        with np.errstate(all="ignore"):  # extreme parameters: reported below, not warned
            x0 = node.block.initial_state(arrays, batch)
        if not np.isfinite(x0).all():
            errors.add(node.where, f"the initial state of {path} ({node.block.__name__}) is not "
                                   "finite for these parameter values (NaN or inf)")
            continue
        outs = [PortRef(path, o.name) for o in node.block.outputs]
        r = node.block.rate.kind
        built.append(Node(
            index=index[path], path=path, block=node.block, params=params, arrays=arrays,
            values=node.params[0],
            inputs=tuple(
                (index[driver[PortRef(path, i.name)].path],
                 [o.name for o in nodes[driver[PortRef(path, i.name)].path].block.outputs]
                 .index(driver[PortRef(path, i.name)].port))
                for i in node.block.inputs
            ),
            kind=kind[path], every=every[path],
            stateful=r in ("continuous", "discrete") and (r == "discrete" or x0.shape[1] > 0),
            x0=x0, noise=node.block.noise_size(node.params[0]),
            output_shapes=tuple(tuple(ports.out_shape[o]) for o in outs),
            output_units=tuple(ports.out_unit[o] for o in outs),
        ))
    return built


def plan(diagram: FlatDiagram, built: list[Node], schedule_paths: list[str],
         errors: ErrorCollector) -> Plan:
    """The Plan: steps, the logging period (a whole number of steps), every block's
    check of the run's length, the logged signals."""
    index = {n.path: n.index for n in built}
    dt = diagram.simulation.dt
    n_steps = int(round(diagram.simulation.duration / dt))
    log_every = 1
    if diagram.log.every_s is not None:
        k = _is_multiple(diagram.log.every_s, dt)
        if k is None:
            errors.add(Where(diagram.file, None, "log.every"),
                       f"log.every = {diagram.log.every_s:g} s is not a whole number of steps "
                       f"of dt = {dt:g} s")
        else:
            log_every = k
    for node in diagram.nodes.values():
        problem = node.block.check_run(node.params[0], n_steps * dt)
        if problem:
            errors.add(node.where, problem)
    logged = []
    for key, ref in diagram.log.signals:
        n = built[index[ref.path]]
        k = [o.name for o in n.block.outputs].index(ref.port)
        logged.append(LoggedSignal(key, n.index, k, n.output_shapes[k], n.output_units[k]))
    errors.raise_if_any()
    if not math.isfinite(n_steps) or n_steps < 1:
        n_steps = 1
    schedule = tuple(index[p] for p in schedule_paths)
    return Plan(diagram, tuple(built), schedule, dt, n_steps, log_every, tuple(logged))


def call_schedule(diagram: FlatDiagram, pg: nx.DiGraph) -> list[str]:
    """Block calls per tick in dependency order, a block repeated only where it must be.

    A block's ``output`` computes all its outputs at once, so blocks are ordered by a
    block graph (edge a -> b when b has an output reading a's signal). A cycle in that graph
    without an algebraic loop arises when a block has outputs that read only its state and
    others that read inputs fed back from those (the rotor: its angle drives the ripple
    block, whose ripple drives the rotor's reaction torque). Such a strongly connected set
    is scheduled by rounds: call each member whose pending outputs are all computable; if
    none is, call the one that can already give the most pending outputs (its state
    outputs) and call it again later. Ties break by name, so the schedule is fixed.
    """
    nodes = diagram.nodes
    driver = {(w.dst.path, w.dst.port): (w.src.path, w.src.port) for w in diagram.wires}
    reads = {p: feedthrough(n) for p, n in nodes.items()}
    bg = nx.DiGraph()
    bg.add_nodes_from(nodes)
    for (dpath, dport), (spath, _) in driver.items():
        if any(dport in ins for ins in reads[dpath].values()):
            bg.add_edge(spath, dpath)
    cond = nx.condensation(bg)
    key = {c: min(cond.nodes[c]["members"]) for c in cond}
    valid: set[tuple[str, str]] = set()
    calls: list[str] = []

    def ready(path, out):
        return all(driver.get((path, i)) in valid for i in reads[path][out.name])

    called: set[str] = set()

    def call(path):
        calls.append(path)
        called.add(path)
        for o in nodes[path].block.outputs:
            if ready(path, o):
                valid.add((path, o.name))

    for comp in _grouped_order(cond, key):
        members = sorted(cond.nodes[comp]["members"])
        pending = {m: {o.name for o in nodes[m].block.outputs} for m in members}
        while any(pending.values()):
            progressed = False
            for m in members:
                outs = [o for o in nodes[m].block.outputs if o.name in pending[m]]
                if outs and all(ready(m, o) for o in outs):
                    call(m)
                    pending[m] = set()
                    progressed = True
            if progressed:
                continue
            # No member is complete: call the one that unblocks most signals now.
            gain = {m: sum(ready(m, o) for o in nodes[m].block.outputs if o.name in pending[m])
                    for m in members}
            best = max(members, key=lambda m: (gain[m], [-ord(c) for c in m]))
            if gain[best]:
                call(best)
                pending[best] -= {n for (p, n) in valid if p == best}
                progressed = True
            if not progressed:  # unreachable: the port graph has no cycle here
                raise RuntimeError(f"cannot schedule {members}")
        for m in members:
            if m not in called:
                calls.append(m)
    return calls


def _subsystem(path: str) -> str:
    return path.rsplit("/", 1)[0] if "/" in path else ""


def _grouped_order(cond: nx.DiGraph, key: dict) -> list:
    """A topological order of the condensation ``cond``: among the ready components, one of
    the subsystem instance of the component taken last (so that an instance's calls form
    few runs: the compiled backend calls each run as one function), else the first by
    ``key`` (the smallest member path). Deterministic."""
    import heapq

    group = {c: _subsystem(key[c]) for c in cond}
    indeg = {c: cond.in_degree(c) for c in cond}
    ready: list = []  # (key, component), all ready components
    by_group: dict[str, list] = {}  # the ready ones per instance
    for c in cond:
        if indeg[c] == 0:
            heapq.heappush(ready, (key[c], c))
            heapq.heappush(by_group.setdefault(group[c], []), (key[c], c))
    done: set = set()
    order: list = []
    last = None
    while len(order) < len(indeg):
        mine = by_group.get(last, [])
        while mine and mine[0][1] in done:
            heapq.heappop(mine)
        if mine:
            _, c = heapq.heappop(mine)
        else:
            while ready[0][1] in done:
                heapq.heappop(ready)
            _, c = heapq.heappop(ready)
        done.add(c)
        order.append(c)
        last = group[c]
        for nxt in cond.successors(c):
            indeg[nxt] -= 1
            if indeg[nxt] == 0:
                heapq.heappush(ready, (key[nxt], nxt))
                heapq.heappush(by_group.setdefault(group[nxt], []), (key[nxt], nxt))
    return order
