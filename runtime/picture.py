"""The resolved diagram as a picture (PNG or SVG) and as Graphviz dot text."""

from __future__ import annotations

import networkx as nx

from acsflow.runtime.graph import DISCRETE, Plan


def block_graph(plan: Plan) -> nx.DiGraph:
    """Blocks as nodes (with type and rate), one edge per wire labelled with its ports."""
    g = nx.DiGraph()
    for n in plan.nodes:
        g.add_node(n.path, type=n.block.__name__, discrete=n.kind == DISCRETE)
    for n in plan.nodes:
        for inp, (src, k) in zip(n.block.inputs, n.inputs, strict=True):
            s = plan.nodes[src]
            label = f"{s.block.outputs[k].name}->{inp.name}"
            if g.has_edge(s.path, n.path):
                label = g.edges[s.path, n.path]["label"] + "\n" + label
            g.add_edge(s.path, n.path, label=label)
    return g


def to_dot(plan: Plan) -> str:
    """Graphviz source of the block graph (for users who have ``dot``)."""
    g = block_graph(plan)
    lines = [f'digraph "{plan.diagram.name}" {{', "  rankdir=LR; node [shape=box];"]
    for node, data in g.nodes(data=True):
        lines.append(f'  "{node}" [label="{node}\\n{data["type"]}"];')
    for a, b, data in g.edges(data=True):
        lines.append(f'  "{a}" -> "{b}" [label="{data["label"]}"];')
    lines.append("}")
    return "\n".join(lines)


def draw(plan: Plan, path: str) -> None:
    """Draw the block graph with matplotlib; discrete blocks are shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from acsflow.runtime.results import atomic_write

    g = block_graph(plan)
    # Layers by longest path over the feedthrough-free condensation keep feedback visible.
    layers: dict[str, int] = {}
    cond = nx.condensation(g)
    for comp in nx.topological_sort(cond):
        preds = [layers[next(iter(cond.nodes[p]["members"]))] for p in cond.predecessors(comp)]
        for member in sorted(cond.nodes[comp]["members"]):
            layers[member] = (max(preds) + 1) if preds else 0
    for node in g:
        g.nodes[node]["layer"] = layers[node]
    pos = nx.multipartite_layout(g, subset_key="layer")
    width = max(8, 2.2 * (max(layers.values()) + 1))
    height = max(5, 0.9 * max(list(layers.values()).count(k) for k in set(layers.values())))
    fig, ax = plt.subplots(figsize=(width, height))
    colors = ["#cfe3ff" if g.nodes[n]["discrete"] else "#e8e8e8" for n in g]
    nx.draw_networkx_nodes(g, pos, ax=ax, node_color=colors, node_shape="s", node_size=2600)
    nx.draw_networkx_labels(g, pos, ax=ax, font_size=7,
                            labels={n: f"{n}\n{g.nodes[n]['type']}" for n in g})
    nx.draw_networkx_edges(g, pos, ax=ax, arrows=True, node_size=2600,
                           connectionstyle="arc3,rad=0.12", arrowsize=12)
    nx.draw_networkx_edge_labels(g, pos, ax=ax, font_size=6,
                                 edge_labels=nx.get_edge_attributes(g, "label"))
    ax.set_title(f"{plan.diagram.name} ({plan.diagram.file})")
    ax.axis("off")
    fmt = "svg" if path.lower().endswith(".svg") else "png"
    atomic_write(path, lambda fh: fig.savefig(fh, format=fmt, dpi=110, bbox_inches="tight"))
    plt.close(fig)
