"""acsflow graph: a layered left-to-right picture with every wire of the file drawn."""

from __future__ import annotations

import os
import re

import yaml

from acsflow.cli import main
from acsflow.registry import REGISTRY
from acsflow.runtime.graph import resolve
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.picture import build, draw, wire_path

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
AXIS = os.path.join(ROOT, "diagrams", "axis.yaml")
WHEEL = os.path.join(ROOT, "diagrams", "wheel.yaml")


def file_wires(path: str) -> list[tuple[str, str]]:
    """(source, destination) of every connection line and of every outport (drawn to its
    tab ``out:NAME``), read with plain PyYAML."""
    with open(path) as fh:
        data = yaml.safe_load(fh)
    wires = [tuple(s.strip() for s in c.split("->")) for c in data.get("connections") or []]
    return wires + [(src, f"out:{name}.{name}") for name, src in
                    (data.get("outports") or {}).items()]


def plan(path):
    return resolve(load_diagram(path, REGISTRY))


def test_axis_png_draws_every_wire_of_the_file(tmp_path, capsys):
    png = tmp_path / "axis.png"
    assert main(["graph", AXIS, "--out", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"
    want = file_wires(AXIS)
    assert capsys.readouterr().out == f"wrote {png} ({len(want)} wires)\n"
    drawn = draw(plan(AXIS), str(tmp_path / "again.png"))
    assert sorted((f"{w.src}.{w.src_port}", f"{w.dst}.{w.dst_port}") for w in drawn) == \
        sorted(want)


def test_svg_has_one_group_per_wire(tmp_path):
    svg = tmp_path / "axis.svg"
    draw(plan(AXIS), str(svg))
    ids = re.findall(r'<g id="wire-(\d+)"', svg.read_text())
    assert sorted(map(int, ids)) == list(range(len(file_wires(AXIS))))


def test_the_feedback_loop_is_drawn_back():
    """body -> sensor -> error -> pid -> wheel -> body is a loop: at least one of its wires runs
    right to left, and every wire starts at its source's right edge and ends at its
    destination's left edge."""
    level = build(plan(AXIS))
    loop = {("body", "sensor"), ("sensor", "error"), ("error", "pid"), ("pid", "wheel"),
            ("wheel", "body")}
    backs = []
    for w in level.wires:
        path, back = wire_path(level, w)
        src, dst = level.boxes[w.src], level.boxes[w.dst]
        assert abs(path.vertices[0][0] - (src.x + src.w / 2)) < 1e-9
        assert abs(path.vertices[-1][0] - (dst.x - dst.w / 2)) < 1e-9
        if (w.src, w.dst) in loop:
            backs.append(back)
    assert len(backs) == 5 and any(backs) and not all(backs)


def test_boxes_do_not_overlap():
    level = build(plan(AXIS), expand=True)
    boxes = list(level.boxes.values()) + list(level.boxes["wheel"].inner.boxes.values())
    inside = {id(b) for b in level.boxes["wheel"].inner.boxes.values()}
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            if a.name == "wheel" and id(b) in inside:
                continue  # the cluster holds them
            apart = (abs(a.x - b.x) >= (a.w + b.w) / 2 - 1e-6
                     or abs(a.y - b.y) >= (a.h + b.h) / 2 - 1e-6)
            assert apart, (a.name, b.name)


def test_expand_draws_the_subsystem_as_a_cluster(tmp_path):
    with open(WHEEL) as fh:
        wheel = yaml.safe_load(fh)
    inner = (len(wheel["connections"]) + sum(len(v["to"]) for v in wheel["inports"].values())
             + len(wheel["outports"]))
    drawn = draw(plan(AXIS), str(tmp_path / "x.png"), expand=True)
    assert len(drawn) == len(file_wires(AXIS)) + inner
    level = build(plan(AXIS), expand=True)
    cluster = level.boxes["wheel"]
    assert cluster.kind == "cluster" and {"rotor", "motor", "in:command", "out:torque"} <= set(
        cluster.inner.boxes)
    x0, x1, y0, y1 = cluster.x - cluster.w / 2, cluster.x + cluster.w / 2, \
        cluster.y - cluster.h / 2, cluster.y + cluster.h / 2
    for b in cluster.inner.boxes.values():
        assert x0 <= b.x - b.w / 2 and b.x + b.w / 2 <= x1
        assert y0 <= b.y - b.h / 2 and b.y + b.h / 2 <= y1


def test_a_subsystem_alone_shows_its_ports(tmp_path):
    with open(WHEEL) as fh:
        wheel = yaml.safe_load(fh)
    drawn = draw(plan(WHEEL), str(tmp_path / "w.svg"))
    assert len(drawn) == len(wheel["connections"]) + 3 + len(wheel["outports"])
