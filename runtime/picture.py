"""The diagram as a picture people can read (``acsflow graph``): PNG or SVG.

A layered left-to-right layout: grandalf's Sugiyama layout (pure Python; no Graphviz),
turned so that layers run left to right. Each block is a box, inputs on its left edge,
outputs on its right edge, titled ``name`` and its type; discrete blocks are shaded blue.
Every connection line of the file is one wire from port to port, routed through
grandalf's dummy vertices where it spans layers; a wire the layering had to turn around
(feedback) is drawn dashed red, leaving to the right and coming back to enter from the
left. A subsystem is a green box with its inports and outports as ports; ``expand``
draws each one as a cluster holding its own blocks (one level). A file's own inports and
outports (a subsystem drawn alone, or a cluster) are small port tabs at its left and
right, with one wire per inport target and per outport. So the wires drawn are exactly
the file's connections, plus its inport targets and outports (and those of each
expanded subsystem); ``draw`` returns them. In SVG each wire is a group ``wire-<n>``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from acsflow.runtime.graph import DISCRETE, Plan
from acsflow.runtime.loader import WIRE
from acsflow.runtime.yamlfile import load_yaml

FONT = 8.0  # pt; the drawing's unit is the point, so text and boxes scale together
CHAR = 0.62 * FONT  # average character width, pt
LABEL = FONT - 2.5  # port labels
LABEL_CHAR = 0.62 * LABEL
PITCH = 14.0  # pt between ports
TITLE = 26.0  # pt for a box's two title lines
PAD = 14.0  # pt inside a cluster
COLORS = {"block": "#ececec", "discrete": "#cfe3ff", "subsystem": "#d8f0d0",
          "cluster": "#f6fbf4", "port": "#fff4c8"}


@dataclass
class Box:
    """A block, a subsystem (collapsed, or a cluster holding ``inner``) or a port tab."""

    name: str
    title: str
    kind: str  # a key of COLORS
    inputs: list[str]
    outputs: list[str]
    inner: Level | None = None
    w: float = 0.0
    h: float = 0.0
    x: float = 0.0  # centre, pt
    y: float = 0.0

    def size(self) -> None:
        if self.inner is not None:
            x0, x1, y0, y1 = self.inner.bbox
            self.w = x1 - x0 + 2 * PAD
            self.h = y1 - y0 + 2 * PAD + TITLE
            return
        lines = self.title.split("\n")
        labels = 0.0 if self.kind == "port" else LABEL_CHAR * (
            max((len(p) for p in self.inputs), default=0)
            + max((len(p) for p in self.outputs), default=0))
        self.w = max(max(len(t) for t in lines) * CHAR + labels + 20, 40.0)
        n = max(len(self.inputs), len(self.outputs), 1)
        self.h = (n * PITCH + 8) if self.kind == "port" else max(n * PITCH + 10, TITLE + 8)

    def port(self, name: str, side: str) -> tuple[float, float]:
        """Where a wire meets the box: inputs on the left edge, outputs on the right."""
        if self.inner is not None:  # a cluster: through its edge to the inner port tab
            tab = self.inner.boxes[f"{'in' if side == 'in' else 'out'}:{name}"]
            return (tab.x - tab.w / 2 if side == "in" else tab.x + tab.w / 2), tab.y
        names = self.inputs if side == "in" else self.outputs
        i, n = names.index(name), len(names)
        top = self.y + self.h / 2 - (0 if self.kind == "port" else 4)
        usable = self.h - (0 if self.kind == "port" else 8)
        y = top - usable * (i + 0.5) / n
        return (self.x - self.w / 2 if side == "in" else self.x + self.w / 2), y


@dataclass
class Wire:
    src: str
    src_port: str
    dst: str
    dst_port: str
    points: list[tuple[float, float]] = field(default_factory=list)  # via, src to dst


@dataclass
class Level:
    """The boxes and wires of one diagram file (the top, or an expanded subsystem)."""

    boxes: dict[str, Box]
    wires: list[Wire]
    bbox: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    def shift(self, dx: float, dy: float) -> None:
        for b in self.boxes.values():
            b.x, b.y = b.x + dx, b.y + dy
            if b.inner is not None:
                b.inner.shift(dx, dy)
        for w in self.wires:
            w.points = [(x + dx, y + dy) for x, y in w.points]
        x0, x1, y0, y1 = self.bbox
        self.bbox = (x0 + dx, x1 + dx, y0 + dy, y1 + dy)

    def all_wires(self) -> list[Wire]:
        out = list(self.wires)
        for b in self.boxes.values():
            if b.inner is not None:
                out += b.inner.all_wires()
        return out


# ----- the structure, from the files ----------------------------------------------------
def _targets(spec) -> list[str]:
    targets = spec.get("to", []) if isinstance(spec, dict) else spec
    return list(targets) if isinstance(targets, list) else [targets]


def read_level(plan: Plan, file: str, prefix: str, expand: bool, top: bool) -> Level:
    """The boxes and wires of ``file`` (flattened under ``prefix``); the plan gives the
    leaf blocks' ports and rates (the files are already checked)."""
    data = load_yaml(file)
    kinds = {n.path: n.kind for n in plan.nodes}
    boxes: dict[str, Box] = {}
    wires: list[Wire] = []
    for name, spec in (data.get("blocks") or {}).items():
        kind = spec["type"]
        path = f"{prefix}{name}"
        if kind.endswith((".yaml", ".yml")):
            sub = os.path.join(os.path.dirname(file), kind)
            sdata = load_yaml(sub)
            ins = [str(k) for k in sdata.get("inports") or {}]
            outs = [str(k) for k in sdata.get("outports") or {}]
            inner = read_level(plan, sub, f"{path}/", False, False) if expand else None
            boxes[name] = Box(name, f"{name}\n{kind}", "cluster" if inner else "subsystem",
                              ins, outs, inner)
        else:
            block = plan.diagram.nodes[path].block
            boxes[name] = Box(name, f"{name}\n{kind}",
                              "discrete" if kinds.get(path) == DISCRETE else "block",
                              [i.name for i in block.inputs], [o.name for o in block.outputs])
    for text in data.get("connections") or []:
        m = WIRE.match(text)
        (a, p), (b, q) = m.group(1).rsplit(".", 1), m.group(2).rsplit(".", 1)
        wires.append(Wire(a, p, b, q))
    for name, spec in (data.get("inports") or {}).items():
        boxes[f"in:{name}"] = Box(f"in:{name}", str(name), "port", [], [str(name)])
        for t in _targets(spec):
            b, q = t.rsplit(".", 1)
            wires.append(Wire(f"in:{name}", str(name), b, q))
    for name, src in (data.get("outports") or {}).items():
        boxes[f"out:{name}"] = Box(f"out:{name}", str(name), "port", [str(name)], [])
        a, p = src.rsplit(".", 1)
        wires.append(Wire(a, p, f"out:{name}", str(name)))
    level = Level(boxes, wires)
    layout(level)
    return level


# ----- layout ----------------------------------------------------------------------------
class _VertexView:
    def __init__(self, w: float, h: float):
        self.w, self.h, self.xy = w, h, (0.0, 0.0)


class _EdgeView:
    def __init__(self):
        self.path: list[tuple[float, float]] = []

    def setpath(self, points) -> None:
        self.path = list(points)


def layout(level: Level) -> None:
    """Place the boxes (grandalf Sugiyama, turned left to right) and route the wires."""
    from grandalf.graphs import Edge, Graph, Vertex
    from grandalf.layouts import SugiyamaLayout

    for b in level.boxes.values():
        b.size()
    verts = {}
    for name, b in level.boxes.items():
        v = Vertex(name)
        v.view = _VertexView(b.h, b.w)  # grandalf's layers run down: swap w and h
        verts[name] = v
    edges = {}
    for w in level.wires:
        if w.src != w.dst and (w.src, w.dst) not in edges:
            e = Edge(verts[w.src], verts[w.dst])
            e.view = _EdgeView()
            edges[(w.src, w.dst)] = e
    graph = Graph(list(verts.values()), list(edges.values()))
    offset = 0.0  # components side by side along the layers' width (down the page)
    for comp in graph.C:
        sug = SugiyamaLayout(comp)
        sug.xspace, sug.yspace = 22.0, 70.0
        sug.init_all()
        sug.draw()
        xs = [v.view.xy[0] - v.view.w / 2 for v in comp.sV]
        shift = offset - min(xs)
        for v in comp.sV:
            gx, gy = v.view.xy
            box = level.boxes[v.data]
            box.x, box.y = gy, -(gx + shift)
        for e in comp.sE:
            e.view.path = [(gy, -(gx + shift)) for gx, gy in e.view.path]
        offset = max(v.view.xy[0] + v.view.w / 2 for v in comp.sV) + shift + 30.0
    _tabs_to_the_sides(level)
    bbox = _bbox(level.boxes.values())
    for key, group in _by_edge(level.wires).items():
        via = edges[key].view.path[1:-1] if key in edges else []
        for i, w in enumerate(group):
            off = 5.0 * (i - (len(group) - 1) / 2)
            w.points = [(x, y + off) for x, y in via]
    level.bbox = (bbox[0] - 10, bbox[1] + 10, bbox[2] - 10, bbox[3] + 10)


def _tabs_to_the_sides(level: Level) -> None:
    """Inport tabs in a column left of everything, outport tabs right of everything."""
    inner = [b for b in level.boxes.values() if b.kind != "port"] or list(level.boxes.values())
    x0, x1, _, _ = _bbox(inner)
    for side in ("in:", "out:"):
        tabs = sorted((b for b in level.boxes.values() if b.name.startswith(side)),
                      key=lambda b: -b.y)
        width = max((b.w for b in tabs), default=0.0)
        for k, b in enumerate(tabs):
            b.x = x0 - 40 - width / 2 if side == "in:" else x1 + 40 + width / 2
            if k and tabs[k - 1].y - b.y < (tabs[k - 1].h + b.h) / 2 + 6:  # no overlap
                b.y = tabs[k - 1].y - (tabs[k - 1].h + b.h) / 2 - 6


def _bbox(boxes) -> tuple[float, float, float, float]:
    boxes = list(boxes)
    return (min(b.x - b.w / 2 for b in boxes), max(b.x + b.w / 2 for b in boxes),
            min(b.y - b.h / 2 for b in boxes), max(b.y + b.h / 2 for b in boxes))


def _by_edge(wires) -> dict[tuple[str, str], list[Wire]]:
    out: dict[tuple[str, str], list[Wire]] = {}
    for w in wires:
        out.setdefault((w.src, w.dst), []).append(w)
    return out


def place_clusters(level: Level) -> None:
    """Move each cluster's inner drawing into its box (after the parent's layout)."""
    for b in level.boxes.values():
        if b.inner is not None:
            x0, x1, y0, y1 = b.inner.bbox
            b.inner.shift(b.x - (x0 + x1) / 2, b.y - TITLE / 2 - (y0 + y1) / 2)
            place_clusters(b.inner)


# ----- drawing ---------------------------------------------------------------------------
def wire_path(level: Level, w: Wire):
    """A matplotlib Path from the source port to the destination port: cubic segments
    with horizontal tangents; feedback wires turn around at both ends."""
    from matplotlib.path import Path

    src, dst = level.boxes[w.src], level.boxes[w.dst]
    p0, p1 = src.port(w.src_port, "out"), dst.port(w.dst_port, "in")
    back = p1[0] <= p0[0] + 1.0
    via = list(w.points)
    if back and not via:  # a lane under both boxes
        lane = min(src.y - src.h / 2, dst.y - dst.h / 2) - 16.0
        via = [(p0[0], lane), (p1[0], lane)]
    pts = [p0, *via, p1]
    dirs = [1.0] + [-1.0 if back else 1.0] * len(via) + [1.0]
    verts, codes = [p0], [Path.MOVETO]
    for i in range(len(pts) - 1):
        (a, da), (b, db) = (pts[i], dirs[i]), (pts[i + 1], dirs[i + 1])
        dx, dy = abs(b[0] - a[0]), abs(b[1] - a[1])
        k = max(18.0, 0.45 * dx) if da == db else 30.0 + 0.4 * dy
        verts += [(a[0] + da * k, a[1]), (b[0] - db * k, b[1]), b]
        codes += [Path.CURVE4] * 3
    return Path(verts, codes), back


def _draw_box(ax, b: Box) -> None:
    from matplotlib.patches import FancyBboxPatch

    x0, y0 = b.x - b.w / 2, b.y - b.h / 2
    ax.add_patch(FancyBboxPatch((x0, y0), b.w, b.h, boxstyle="round,pad=0,rounding_size=4",
                                fc=COLORS[b.kind], ec="#444444",
                                lw=1.4 if b.kind == "subsystem" else 0.8, zorder=1))
    if b.inner is not None:
        ax.text(x0 + 6, y0 + b.h - 6, b.title.replace("\n", "  "), ha="left", va="top",
                fontsize=FONT, weight="bold", zorder=2)
        return
    name, _, kind = b.title.partition("\n")
    ax.text(b.x, b.y + (4 if kind else 0), name, ha="center", va="center", fontsize=FONT,
            weight="bold", zorder=2)
    if kind:
        ax.text(b.x, b.y - 7, kind, ha="center", va="center", fontsize=FONT - 1.5,
                color="#333333", zorder=2)
    for side, names in (("in", b.inputs), ("out", b.outputs)):
        for n in names:
            x, y = b.port(n, side)
            ax.plot([x], [y], "o", ms=2.5, color="#222222", zorder=3)
            if b.kind != "port":
                ax.text(x + (3 if side == "in" else -3), y, n, fontsize=LABEL,
                        ha="left" if side == "in" else "right", va="center",
                        color="#555555", zorder=2)


def _draw_level(ax, level: Level, count: list[int]) -> None:
    from matplotlib.patches import FancyArrowPatch

    for b in level.boxes.values():
        _draw_box(ax, b)
        if b.inner is not None:
            _draw_level(ax, b.inner, count)
    for w in level.wires:
        path, back = wire_path(level, w)
        arrow = FancyArrowPatch(path=path, arrowstyle="-|>", mutation_scale=8,
                                lw=0.9, color="#b22222" if back else "#1f3f77",
                                linestyle="--" if back else "-", zorder=4)
        arrow.set_gid(f"wire-{count[0]}")
        count[0] += 1
        ax.add_patch(arrow)


def build(plan: Plan, expand: bool = False) -> Level:
    """The laid-out top level of ``plan``'s diagram file (clusters placed)."""
    level = read_level(plan, plan.diagram.file, "", expand, True)
    place_clusters(level)
    return level


def draw(plan: Plan, path: str, expand: bool = False) -> list[Wire]:
    """Draw the diagram into ``path`` (.png or .svg); returns the wires drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from acsflow.runtime.results import atomic_write

    level = build(plan, expand)
    x0, x1, y0, y1 = level.bbox
    x0, x1, y0, y1 = x0 - 20, x1 + 20, y0 - 30, y1 + 40
    fig = plt.figure(figsize=((x1 - x0) / 72.0, (y1 - y0) / 72.0))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.axis("off")
    count = [0]
    _draw_level(ax, level, count)
    ax.text(x0 + 10, y1 - 10, f"{plan.diagram.name} ({plan.diagram.file})", ha="left",
            va="top", fontsize=FONT + 2, weight="bold")
    fmt = "svg" if path.lower().endswith(".svg") else "png"
    atomic_write(path, lambda fh: fig.savefig(fh, format=fmt, dpi=110))
    plt.close(fig)
    return level.all_wires()
