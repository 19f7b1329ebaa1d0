"""Recovery on wheel arrays, measured (docs/recovery.md): recovery on against off.

Not a test (pytest collects test_*.py only): ``python tests/plant/array_recovery_study.py
pyramid|three [--out DIR]`` runs the diagrams of diagrams/arrays/ (compiled backend; a cold
build takes minutes) and prints the tables of docs/recovery.md. Declarations come from a
schedule (FlagSchedule): DECLARE_MIN after the onset [R] (the physics CUSUM's median
detection delay on large faults, docs/envelope.md), down DECLARE_MIN after the removal.
Pointing is the angle between each commanded and actual body axis (PointingError.pointing).
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ARRAYS = os.path.join(ROOT, "diagrams", "arrays")
SETPOINT_DEG = [2.5, -5.0, 5.0]  # the array diagrams' setpoints; the body starts there
DECLARE_MIN = 0.3  # [R] declaration delay after onset and after removal
SPEC_DEG = 0.2  # the thesis's pointing specification (section 2.1): recovered below it
TOP_SPEED = 66.5  # rad/s, the wheel's top speed at +5 V (reaction_wheel.md 1.8)


def recovered_after(t_min, err_deg, start_min, limit_deg, stop_min=np.inf):
    """Minutes from ``start_min`` until ``err_deg`` stays below ``limit_deg`` (up to
    ``stop_min``), or NaN if it never does."""
    window = (t_min >= start_min) & (t_min < stop_min)
    bad = np.flatnonzero(window & (err_deg >= limit_deg))
    if bad.size == 0:
        return 0.0
    last = bad[-1] + 1
    if last >= len(t_min) or t_min[last] >= stop_min:
        return float("nan")
    return float(t_min[last] - start_min)


def pyramid(out: str | None) -> list[dict]:
    """4-wheel pyramid: each wheel alone, V_bus 0 from 20 min on and current limit 0.15 A for
    20-80 min, recovery on and off; 120 min."""
    import acsflow.api as af

    onset, removal, duration = 20.0, 80.0, 120.0
    cases = []
    for wheel in (1, 2, 3, 4):
        for kind, rows, end in (("V_bus 0 V", [[onset, 1e9, 0.0]], duration),
                                ("i_max 0.15 A", [[onset, removal, 0.15]], removal)):
            for rec in (True, False):
                cases.append(dict(wheel=wheel, kind=kind, rows=rows, end=end, recovery=rec))
    batch = {"recovery": [c["recovery"] for c in cases],
             "declarations": [[[onset + DECLARE_MIN, c["end"] + DECLARE_MIN, c["wheel"]]]
                              for c in cases]}
    for w in (1, 2, 3, 4):
        batch[f"w{w}_vbus_faults"] = [c["rows"] if c["wheel"] == w and c["kind"][0] == "V"
                                      else [] for c in cases]
        batch[f"w{w}_current_faults"] = [c["rows"] if c["wheel"] == w and c["kind"][0] == "i"
                                         else [] for c in cases]
    d = (af.load(os.path.join(ARRAYS, "acs_array4.yaml"))
         .set(angle0=list(np.radians(SETPOINT_DEG))).batch(batch))
    r = d.simulate(duration=duration * 60.0, backend="compiled")
    if out:
        r.save(os.path.join(out, "pyramid.npz"))
    t = np.asarray(r.time) / 60.0
    point = np.degrees(np.asarray(r["pointing.pointing"])).max(axis=2)  # (T, B)
    rows = []
    for b, c in enumerate(cases):
        decl = onset + DECLARE_MIN
        after = t >= decl
        rows.append(dict(
            wheel=c["wheel"], fault=c["kind"], recovery="on" if c["recovery"] else "off",
            max_after_decl=point[after, b].max(),
            max_after_2min=point[t >= decl + 2.0, b].max(),
            to_spec_min=recovered_after(t, point[:, b], onset, SPEC_DEG, c["end"]),
            speed_range=(np.asarray(r["wheel_speed.y"])[:, b].min(),
                         np.asarray(r["wheel_speed.y"])[:, b].max())))
    return rows


def three(out: str | None) -> list[dict]:
    """3 orthogonal wheels: each wheel alone at 0.15 A for 100 min (20-120 min; no wheel can
    hold its friction), recovery on and off; 200 min."""
    import acsflow.api as af

    onset, removal, duration = 20.0, 120.0, 200.0
    cases = [dict(wheel=w, recovery=rec) for w in (1, 2, 3) for rec in (True, False)]
    batch = {"recovery": [c["recovery"] for c in cases],
             "declarations": [[[onset + DECLARE_MIN, removal + DECLARE_MIN, c["wheel"]]]
                              for c in cases]}
    for w in (1, 2, 3):
        batch[f"w{w}_current_faults"] = [[[onset, removal, 0.15]] if c["wheel"] == w else []
                                         for c in cases]
    d = (af.load(os.path.join(ARRAYS, "acs_array3.yaml"))
         .set(angle0=list(np.radians(SETPOINT_DEG))).batch(batch))
    r = d.simulate(duration=duration * 60.0, backend="compiled")
    if out:
        r.save(os.path.join(out, "three.npz"))
    t = np.asarray(r.time) / 60.0
    point = np.degrees(np.asarray(r["pointing.pointing"]))  # (T, B, 3)
    speed = np.abs(np.asarray(r["wheel_speed.y"]))
    during = (t >= onset) & (t < removal)
    rows = []
    for b, c in enumerate(cases):
        lost = c["wheel"] - 1
        healthy = [i for i in range(3) if i != lost]
        worst = point[:, b].max(axis=1)
        rows.append(dict(
            wheel=c["wheel"], recovery="on" if c["recovery"] else "off",
            lost_axis_max=point[during, b, lost].max(),
            lost_axis_above10_min=float(np.sum(point[during, b, lost] > 10.0) * 0.1),
            healthy_speed_max=speed[during][:, b, healthy].max(),
            at_top=bool(speed[during][:, b, healthy].max() >= TOP_SPEED - 0.5),
            back_within10_min=recovered_after(t, worst, removal, 10.0),
            back_to_spec_min=recovered_after(t, worst, removal, SPEC_DEG)))
    return rows


def table(rows: list[dict]) -> str:
    keys = list(rows[0])
    fmt = [lambda v: f"{v:.3g}" if isinstance(v, float) else
           (f"{v[0]:.1f}..{v[1]:.1f}" if isinstance(v, tuple) else str(v))]
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(fmt[0](r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", choices=("pyramid", "three"))
    ap.add_argument("--out", default=None, help="folder for the results (.npz)")
    args = ap.parse_args(argv)
    if args.out:
        os.makedirs(args.out, exist_ok=True)
    rows = pyramid(args.out) if args.study == "pyramid" else three(args.out)
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
