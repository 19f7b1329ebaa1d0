"""A plan cut into subsystem instances and their pieces: the units the compiled backend builds.

An *instance* is the set of leaves that one subsystem file instance holds directly (the
leaves ``acs/wheel_roll/*`` of ``wheel.yaml`` in ``acs.yaml``; the top level's own leaves
form the instance ``""``). Flattening keeps this boundary in the leaf paths.

What the generated code of an instance depends on is its *structure*: its leaves (local
paths, block types, port shapes, static parameter values, states, rates), its wiring inside
and the shapes of what comes in from outside, and the *pieces* it is called in. Instances of
equal structure (three wheels, three detectors) share one compiled module; so do diagrams
that use the same subsystem in the same way.

Pieces follow the scheduler's order (runtime/graph.py: the call schedule prefers to stay in
one instance, so that most instances are one run): phase 1 (outputs) is cut into maximal
runs of calls of one instance (a feedthrough path that leaves an instance and comes back
splits it into two pieces, e.g. a wheel whose speed feeds the PID that commands it); the
integrator's stages are cut the same way; discrete updates are one piece per instance
(their order does not matter: each reads this tick's outputs and writes only its own
state), and so are derivatives, unless they follow the instance's last phase-1 or stage
piece in the same function (where no later piece computes what they read).

With a multi-stage integrator (RK4) the instances the later stages evaluate form *coupled
sets* (:func:`coupled_sets`: linked by a stage output one computes and another reads),
each compiled as one more structure: one function for the later stages, the state update
and the members' discrete updates, and one for each run of the members' consecutive
phase-1 pieces called every tick (their pieces then are *absorbed*: no function of the
instance's own). Session 10's profile put the glue's stage loop (calls, stage state and
derivatives through memory) at the heart of the composed loop's cost.

Every signal of the run lives in one flat float64 buffer per scenario (``sig``), every
integrated state in ``xc`` and every discrete state in ``xd``: an instance owns a contiguous
block of each (its *bases*), and reads what comes from outside through offsets (its
*externals*). Bases and externals are data the glue passes, not part of the structure.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from acsflow.runtime import codegen
from acsflow.runtime.graph import CONTINUOUS, DISCRETE, Plan

META = 10
"""Entries of an instance's int64 data before its external slots: the bases of its blocks
of ``sig``, ``xc``, ``xd`` and ``nz``, the sizes of the five flat buffers, its ``q`` base."""


def instance_of(path: str) -> str:
    """The subsystem instance of a leaf path: ``acs/wheel_roll/motor`` -> ``acs/wheel_roll``."""
    return path.rsplit("/", 1)[0] if "/" in path else ""


def integrated(nd) -> bool:
    """Node ``nd``'s continuous state is advanced by the integrator."""
    return nd.block.rate.kind == "continuous" and nd.x0.shape[1] > 0


@dataclass
class Piece:
    """A run of calls of one instance: ``calls`` are local node indices in call order;
    ``kept`` (stage pieces): the (local node, output) a stage reads, the only ones stored;
    ``der``: the instance's derivatives follow in the same function; ``drop`` (phase-1
    pieces): the (local node, output) no block reads, left to the log ticks' piece."""

    name: str
    calls: tuple[int, ...]
    kept: frozenset | None = None
    der: bool = False
    drop: frozenset = frozenset()


@dataclass
class Instance:
    """One subsystem instance: its leaves (global indices, in local-path order), what it
    reads from outside, its pieces, and its blocks of the flat buffers."""

    path: str
    nodes: list[int]
    local: dict[int, int] = field(default_factory=dict)  # global -> local index
    ext: list[tuple[int, int]] = field(default_factory=list)  # (global node, output) read
    pieces: list[Piece] = field(default_factory=list)  # phase 1, in call order
    stages: list[Piece] = field(default_factory=list)  # the integrator's stages
    logs: list[Piece] = field(default_factory=list)  # at log ticks: the outputs none reads
    out_off: dict[tuple[int, int], int] = field(default_factory=dict)  # (local, j) -> slot
    xc_off: dict[int, int] = field(default_factory=dict)  # local -> offset in its xc block
    xd_off: dict[int, int] = field(default_factory=dict)
    random: list[int] = field(default_factory=list)  # local nodes that draw noise
    q_off: dict[tuple[int, str], int] = field(default_factory=dict)  # (local, param) -> offset
    nz_off: dict[int, int] = field(default_factory=dict)  # random local -> its noise row
    every: dict[str, int] = field(default_factory=dict)  # function -> ticks between calls
    absorbed: set[str] = field(default_factory=set)  # functions its coupled set's have
    n_q: int = 0
    n_nz: int = 0
    q_base: int = 0
    nz_base: int = 0
    n_sig: int = 0
    n_xc: int = 0
    n_xd: int = 0
    sig_base: int = 0
    xc_base: int = 0
    xd_base: int = 0

    def label(self, plan: Plan) -> str:
        return self.path or plan.diagram.name

    def meta(self, layout: Layout) -> list[int]:
        """The int64 data its generated code reads (:data:`META`), then the slots of its
        externals."""
        return ([self.sig_base, self.xc_base, self.xd_base, self.nz_base, layout.n_sig,
                 layout.n_xc, layout.n_xd, layout.n_q, layout.n_nz, self.q_base]
                + [layout.slot[s] for s in self.ext])

    @property
    def has_derivatives(self) -> bool:
        return self.n_xc > 0


@dataclass
class CoupledSet:
    """Instances whose stage pieces read each other's stage outputs (acs.yaml's own leaves
    and its three wheels), compiled as one structure: ``rk`` runs their discrete updates,
    the integrator's later stages and the state update; ``p0``, ``p1``...: each a run of
    consecutive phase-1 pieces of its members called every tick. ``members``: instance
    indices in first-call order; ``calls``: (member position, stage piece name) in the
    stages' call order; ``phases``: name -> (member position, phase-1 piece name);
    ``unit``: its index after the instances in :attr:`Layout.functions`."""

    members: list[int]
    calls: list[tuple[int, str]]
    phases: dict[str, list[tuple[int, str]]] = field(default_factory=dict)
    unit: int = 0

    def meta(self, layout: Layout) -> list[int]:
        """Its members' :meth:`Instance.meta`, one after the other."""
        return [v for r in self.members for v in layout.instances[r].meta(layout)]


@dataclass
class Layout:
    """The whole plan's instances, flat-buffer sizes and slots."""

    instances: list[Instance]
    slot: dict[tuple[int, int], int]  # (global node, output) -> first slot in sig
    calls: list[tuple[int, str]]  # phase 1: (instance index, piece name) in order
    stage_calls: list[tuple[int, str]]
    n_sig: int
    n_xc: int
    n_xd: int
    n_q: int
    n_nz: int
    code_of_slot: np.ndarray  # slot -> index of its (node, output) in node/output order
    functions: list[tuple[int, str]]  # every (unit, function) the glue calls: FN's order
    # (a unit: an instance, or after them a coupled set)

    def xc_slice(self, plan: Plan, i: int) -> slice:
        inst = self.instances[self.owner[i]]
        start = inst.xc_base + inst.xc_off[inst.local[i]]
        return slice(start, start + plan.nodes[i].x0.shape[1])

    def xd_slice(self, plan: Plan, i: int) -> slice:
        inst = self.instances[self.owner[i]]
        start = inst.xd_base + inst.xd_off[inst.local[i]]
        return slice(start, start + plan.nodes[i].x0.shape[1])

    owner: dict[int, int] = field(default_factory=dict)  # global node -> instance index
    log_calls: list[tuple[int, str]] = field(default_factory=list)  # at log ticks, in order
    sets: list[CoupledSet] = field(default_factory=list)  # after ``functions`` in FN


def size(shape: tuple) -> int:
    return int(np.prod(shape)) if shape else 1


def stage_reads(plan: Plan) -> set[tuple[int, int]]:
    """(node, output) the integrator's stages read: the derivatives' inputs and, in turn,
    the inputs of the continuous-kind outputs they need. Only these are re-evaluated at the
    stages; the others (logged only, or read by discrete nodes) are recomputed in phase 1
    of the next tick before anything reads them."""
    nodes = plan.nodes
    cont = [i for i in plan.schedule if nodes[i].kind == CONTINUOUS]
    return codegen.stage_reads(plan, cont, [nd.index for nd in nodes if integrated(nd)])


def _runs(sequence: list[int], owner: dict[int, int]) -> list[tuple[int, list[int]]]:
    """Maximal runs of consecutive calls of one instance: (instance, global calls)."""
    runs: list[tuple[int, list[int]]] = []
    for i in sequence:
        if runs and runs[-1][0] == owner[i]:
            runs[-1][1].append(i)
        else:
            runs.append((owner[i], [i]))
    return runs


def layout(plan: Plan) -> Layout:
    """Cut ``plan`` into instances and pieces, and lay out the flat buffers."""
    nodes = plan.nodes
    paths = sorted({instance_of(nd.path) for nd in nodes})
    index = {p: r for r, p in enumerate(paths)}
    instances = [Instance(p, []) for p in paths]
    owner = {nd.index: index[instance_of(nd.path)] for nd in nodes}
    for nd in sorted(nodes, key=lambda n: n.path):
        instances[owner[nd.index]].nodes.append(nd.index)
    for inst in instances:
        inst.local = {g: k for k, g in enumerate(inst.nodes)}
        for g in inst.nodes:
            nd = nodes[g]
            loc = inst.local[g]
            for s in nd.inputs:
                if owner[s[0]] != owner[g] and s not in inst.ext:
                    inst.ext.append(s)
            for j, shape in enumerate(nd.output_shapes):
                inst.out_off[loc, j] = inst.n_sig
                inst.n_sig += size(shape)
            nx = nd.x0.shape[1]
            if integrated(nd):
                inst.xc_off[loc] = inst.n_xc
                inst.n_xc += nx
            else:
                inst.xd_off[loc] = inst.n_xd
                inst.n_xd += nx
            if nd.block.rate.kind == "discrete" and nd.noise:
                inst.random.append(loc)
                inst.nz_off[loc] = inst.n_nz
                inst.n_nz += nd.noise
            for q in nd.block.params:
                if not q.static:
                    inst.q_off[loc, q.name] = inst.n_q
                    inst.n_q += size(nd.arrays[q.name].shape[1:])
    n_sig = n_xc = n_xd = n_q = n_nz = 0
    slot: dict[tuple[int, int], int] = {}
    for inst in instances:
        inst.sig_base, inst.xc_base, inst.xd_base = n_sig, n_xc, n_xd
        inst.q_base, inst.nz_base = n_q, n_nz
        n_sig, n_xc, n_xd = n_sig + inst.n_sig, n_xc + inst.n_xc, n_xd + inst.n_xd
        n_q, n_nz = n_q + inst.n_q, n_nz + inst.n_nz
        for (loc, j), off in inst.out_off.items():
            slot[inst.nodes[loc], j] = inst.sig_base + off
    calls = []
    deferred = codegen.deferred_outputs(plan)  # read by no block: computed at log ticks only
    for r, run in _runs([i for i in plan.schedule if nodes[i].block.outputs], owner):
        inst = instances[r]
        name = f"p{len(inst.pieces)}"
        inst.pieces.append(Piece(name, tuple(inst.local[i] for i in run), drop=frozenset(
            (inst.local[i], j) for i, j in deferred if owner[i] == r and i in run)))
        calls.append((r, name))
    log_calls = []  # one piece per instance: no output that no block reads feeds another
    for r, inst in enumerate(instances):
        run = [i for i in plan.schedule if owner[i] == r and any(
            (i, j) in deferred for j in range(len(nodes[i].block.outputs)))]
        if run:
            inst.logs.append(Piece("log", tuple(inst.local[i] for i in dict.fromkeys(run)),
                                   frozenset((inst.local[i], j) for i, j in deferred
                                             if owner[i] == r)))
            log_calls.append((r, "log"))
    tab = codegen.tableau_of(plan.diagram.simulation.integrator)
    kept = stage_reads(plan) if tab is not None and len(tab.c) > 1 else set()  # later stages
    staged = [i for i in plan.schedule if nodes[i].kind == CONTINUOUS
              and any((i, j) in kept for j in range(len(nodes[i].block.outputs)))]
    stage_calls = []
    for r, run in _runs(staged, owner):
        inst = instances[r]
        name = f"s{len(inst.stages)}"
        inst.stages.append(Piece(name, tuple(inst.local[i] for i in run), frozenset(
            (inst.local[i], j) for i in run for j in range(len(nodes[i].block.outputs))
            if (i, j) in kept)))
        stage_calls.append((r, name))
    codes = {(nd.index, j): c for c, (nd, j) in enumerate(
        (nd, j) for nd in nodes for j in range(len(nd.block.outputs)))}
    code_of_slot = np.zeros(n_sig, dtype=np.int64)
    for (i, j), first in slot.items():
        code_of_slot[first:first + size(nodes[i].output_shapes[j])] = codes[i, j]
    functions = []
    for inst in instances:
        for piece in inst.pieces:
            inst.every[piece.name] = _common_every([nodes[inst.nodes[c]] for c in piece.calls])
        for piece in inst.stages + inst.logs:
            inst.every[piece.name] = 1
    _merge_derivatives(plan, instances, calls, stage_calls)
    for r, inst in enumerate(instances):
        names = [p.name for p in inst.pieces + inst.stages + inst.logs]
        if inst.has_derivatives and not any(p.der for p in inst.pieces):  # the first stage's
            names.append("der")
            inst.every["der"] = 1
        updated = [nodes[g] for g in inst.nodes if nodes[g].block.rate.kind == "discrete"
                   and (nodes[g].x0.shape[1] or nodes[g].noise)]
        if updated:
            names.append("upd")
            inst.every["upd"] = _common_every(updated)
        functions += [(r, name) for name in names]
    sets = coupled_sets(plan, instances, owner, stage_calls)
    for s, cset in enumerate(sets):
        cset.unit = len(instances) + s
        calls = _absorb_phases(cset, instances, calls)
        functions += [(cset.unit, name) for name in (*cset.phases, "rk")]
    functions = [(r, name) for r, name in functions
                 if r >= len(instances) or name not in instances[r].absorbed]
    return Layout(instances, slot, calls, stage_calls, n_sig, n_xc, n_xd, n_q, n_nz,
                  code_of_slot, functions, owner, log_calls, sets)


def coupled_sets(plan: Plan, instances: list[Instance], owner: dict[int, int],
                 stage_calls: list[tuple[int, str]]) -> list[CoupledSet]:
    """The instances the integrator's later stages evaluate (their stage pieces, their
    derivatives) grouped into :class:`CoupledSet`: two are in one set when a leaf of one
    reads a stage output the other computes. Their stage pieces and discrete updates are
    marked absorbed. None for a one-stage integrator (no later stages)."""
    tab = codegen.tableau_of(plan.diagram.simulation.integrator)
    if tab is None or len(tab.c) < 2:
        return []
    staged = list(dict.fromkeys([r for r, _ in stage_calls] + [
        r for r, inst in enumerate(instances) if inst.has_derivatives]))
    kept = {(instances[r].nodes[loc], j) for r in staged for p in instances[r].stages
            for loc, j in p.kept}
    group = {r: r for r in staged}

    def root(r):
        while group[r] != r:
            r = group[r]
        return r

    for r in staged:
        for g in instances[r].nodes:
            for s in plan.nodes[g].inputs:
                if s in kept and owner[s[0]] != r:
                    group[root(r)] = root(owner[s[0]])
    sets: dict[int, CoupledSet] = {}
    for r in staged:
        found = sets.setdefault(root(r), CoupledSet([], []))
        found.members.append(r)
        instances[r].absorbed |= {p.name for p in instances[r].stages} | {"upd"}
    for r, name in stage_calls:
        found = sets[root(r)]
        found.calls.append((found.members.index(r), name))
    return list(sets.values())


def _absorb_phases(cset: CoupledSet, instances: list[Instance], calls):
    """``calls`` with every run of consecutive phase-1 calls of ``cset``'s members that run
    every tick replaced by one call of the set's function for it (marked absorbed)."""
    out, run = [], []

    def flush():
        if run:
            name = f"p{len(cset.phases)}"
            cset.phases[name] = list(run)
            out.append((cset.unit, name))
            run.clear()

    for r, name in calls:
        if r in cset.members and instances[r].every[name] == 1:
            run.append((cset.members.index(r), name))
            instances[r].absorbed.add(name)
        else:
            flush()
            out.append((r, name))
    flush()
    return out


def _merge_derivatives(plan: Plan, instances: list[Instance], calls, stage_calls) -> None:
    """Mark, in phase 1 and in the stages, the last piece of every instance whose
    derivatives read nothing a later piece computes: its ``der`` follows in that piece (one
    call less, and the values stay in registers instead of going through ``sig``; session 9
    found over a third of the composed loop's time in the small ``der`` functions). In phase
    1 the derivatives are then computed before the discrete updates and the logging instead
    of after: neither changes a signal or an integrated state, so they are the same."""
    nodes = plan.nodes
    for sequence, pieces in ((calls, "pieces"), (stage_calls, "stages")):
        written: dict[tuple[int, int], int] = {}  # (global node, output) -> last call
        found = {}
        for c, (r, name) in enumerate(sequence):
            inst = instances[r]
            found[c] = piece = next(p for p in getattr(inst, pieces) if p.name == name)
            for loc in piece.calls:
                for j in range(len(nodes[inst.nodes[loc]].block.outputs)):
                    if piece.kept is None or (loc, j) in piece.kept:
                        written[inst.nodes[loc], j] = c
        for r, inst in enumerate(instances):
            own = [c for c, (i, _) in enumerate(sequence) if i == r]
            if not inst.has_derivatives or not own or inst.every[found[own[-1]].name] != 1:
                continue
            reads = [s for g in inst.nodes if integrated(nodes[g]) for s in nodes[g].inputs]
            if all(written.get(s, -1) <= own[-1] for s in reads):
                found[own[-1]].der = True


def _common_every(nodes) -> int:
    """The ticks between hits shared by every one of ``nodes`` (all discrete), else 1: the
    glue then calls their function only at those ticks."""
    everies = {nd.every if nd.kind == DISCRETE else 1 for nd in nodes}
    return everies.pop() if len(everies) == 1 else 1
