"""Wheel arrays measured (docs/recovery.md): acs_array3 against acs.yaml, recovery on/off.

Not a test (pytest collects test_*.py only): ``python tests/plant/array_recovery_study.py
compare|pyramid|three|three-fdi|timeline [--out DIR]`` runs the diagrams of diagrams/arrays/
(compiled backend; a cold build takes minutes) and prints the tables of docs/recovery.md.
Declarations come from a schedule (FlagSchedule): DECLARE_MIN after the onset [R] (the
physics CUSUM's median detection delay on large faults, docs/envelope.md), down DECLARE_MIN
after the removal; ``three-fdi`` is ``three`` with the detectors setting the flags instead
(acs_array3_fdi.yaml: a physics CUSUM and FaultIdentifier per wheel); ``timeline`` is the
recovery campaign's w2 current-fault runs (fdi/studies/recovery.py) with their time line.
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


def fault_batch(n: int, cases: list[dict], prefix: str = "") -> dict:
    """The per-wheel fault schedules of ``cases`` as batch lists: ``rows`` on wheel ``wheel``
    (``kind`` "V_bus ..." or "i_max ..."), none elsewhere."""
    return {f"{prefix}w{w}_{key}_faults": [c["rows"] if c["wheel"] == w and c["kind"][0] == letter
                                           else [] for c in cases]
            for w in range(1, n + 1) for key, letter in (("vbus", "V"), ("current", "i"))}


def simulate_cases(diagram: str, n: int, cases: list[dict], onset: float, duration: float):
    """One batched compiled run of ``diagram`` (n wheels), a scenario per case: the fault
    ``rows`` on wheel ``wheel`` (``kind`` "V_bus ..." or "i_max ..."), declared DECLARE_MIN
    after the onset until DECLARE_MIN after ``end``, recovery on or off."""
    import acsflow.api as af

    batch = {"recovery": [c["recovery"] for c in cases],
             "declarations": [[[onset + DECLARE_MIN, c["end"] + DECLARE_MIN, c["wheel"]]]
                              for c in cases], **fault_batch(n, cases)}
    d = (af.load(os.path.join(ARRAYS, diagram))
         .set(angle0=list(np.radians(SETPOINT_DEG))).batch(batch))
    return d.simulate(duration=duration * 60.0, backend="compiled")


def compare(out: str | None) -> list[dict]:
    """acs_array3.yaml (G = I) against diagrams/acs.yaml, 3000 s: setpoint changes, V_bus
    3 V on roll (5-15 min), 0.3 A on yaw (25-40 min); max |difference| of every signal."""
    from test_array_plant import SAME

    import acsflow.api as af

    sets = dict(roll_changes_min=[10], roll_changes_deg=[-3.0], yaw_changes_min=[20],
                yaw_changes_deg=[8.0])
    a = (af.load(os.path.join(ROOT, "diagrams", "acs.yaml"))
         .set(**sets, roll_vbus_faults=[[5, 15, 3.0]], yaw_current_faults=[[25, 40, 0.3]])
         .simulate(duration=3000.0, backend="compiled"))
    b = (af.load(os.path.join(ARRAYS, "acs_array3.yaml"))
         .set(**sets, w1_vbus_faults=[[5, 15, 3.0]], w3_current_faults=[[25, 40, 0.3]])
         .simulate(duration=3000.0, backend="compiled"))
    return [dict(signal=old, max_abs_difference=float(np.max(np.abs(
        np.asarray(a[old]) - np.asarray(b[new])))), max_abs=float(np.max(np.abs(a[old]))))
        for old, new in SAME.items()]


def pyramid(out: str | None) -> list[dict]:
    """4-wheel pyramid: each wheel alone, V_bus 0 or 2 V from 20 min on, current limit 0.15 A
    for 20-80 min, recovery on and off; 120 min."""
    onset, removal, duration = 20.0, 80.0, 120.0
    cases = []
    for wheel in (1, 2, 3, 4):
        for kind, rows, end in (("V_bus 0 V", [[onset, 1e9, 0.0]], duration),
                                ("V_bus 2 V", [[onset, 1e9, 2.0]], duration),
                                ("i_max 0.15 A", [[onset, removal, 0.15]], removal)):
            for rec in (True, False):
                cases.append(dict(wheel=wheel, kind=kind, rows=rows, end=end, recovery=rec))
    r = simulate_cases("acs_array4.yaml", 4, cases, onset, duration)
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


def three(out: str | None, detectors: bool = False) -> list[dict]:
    """3 orthogonal wheels: each wheel alone at 0.15 A for 100 min (20-120 min; no wheel can
    hold its friction), recovery on and off; 200 min. ``detectors``: the flags come from
    a physics CUSUM per wheel (acs_array3_fdi.yaml), not from a schedule."""
    onset, removal, duration = 20.0, 120.0, 200.0
    cases = [dict(wheel=w, kind="i_max 0.15 A", rows=[[onset, removal, 0.15]], end=removal,
                  recovery=rec) for w in (1, 2, 3) for rec in (True, False)]
    if detectors:
        r, pre = simulate_fdi("acs_array3_fdi.yaml", 3, cases, duration), "acs."
    else:
        r, pre = simulate_cases("acs_array3.yaml", 3, cases, onset, duration), ""
    if out:
        r.save(os.path.join(out, "three_fdi.npz" if detectors else "three.npz"))
    t = np.asarray(r.time) / 60.0
    point = np.degrees(np.asarray(r[pre + "pointing" if pre else "pointing.pointing"]))
    speed = np.abs(np.asarray(r[pre + "wheel_speed" if pre else "wheel_speed.y"]))
    during = (t >= onset) & (t < removal)
    rows = []
    for b, c in enumerate(cases):
        lost = c["wheel"] - 1
        healthy = [i for i in range(3) if i != lost]
        worst = point[:, b].max(axis=1)
        row = dict(
            wheel=c["wheel"], recovery="on" if c["recovery"] else "off",
            lost_axis_max=point[during, b, lost].max(),
            lost_axis_above10_min=float(np.sum(point[during, b, lost] > 10.0) * 0.1),
            healthy_speed_max=speed[during][:, b, healthy].max(),
            at_top=bool(speed[during][:, b, healthy].max() >= TOP_SPEED - 0.5),
            back_within10_min=recovered_after(t, worst, removal, 10.0),
            back_to_spec_min=recovered_after(t, worst, removal, SPEC_DEG))
        if detectors:
            row.update(declarations(t, np.asarray(r["flag.y"])[:, b], lost, onset, removal))
        rows.append(row)
    return rows


def simulate_fdi(diagram: str, n: int, cases: list[dict], duration: float):
    """One batched compiled run of an array diagram with detectors (``acs.*`` parameters):
    the fault ``rows`` on wheel ``wheel``, recovery on or off, no scheduled declaration."""
    import acsflow.api as af

    batch = {"acs.recovery": [c["recovery"] for c in cases], **fault_batch(n, cases, "acs.")}
    d = (af.load(os.path.join(ARRAYS, diagram))
         .set({"acs.angle0": list(np.radians(SETPOINT_DEG))}).batch(batch))
    return d.simulate(duration=duration * 60.0, backend="compiled")


def declarations(t_min, flags, wheel: int, onset: float, removal: float) -> dict:
    """The detectors' flags (T, N) of one run: first declaration on the faulty ``wheel``
    after the onset (min after it), its flag's fall after the removal (min after it), and
    the rising edges on the other wheels (wrong-wheel declarations)."""
    up = flags > 0.5
    rise = up & ~np.vstack([np.zeros((1, up.shape[1]), bool), up[:-1]])
    mine = np.flatnonzero(up[:, wheel] & (t_min >= onset))
    down = np.flatnonzero(~up[:, wheel] & (t_min >= removal))
    others = [i for i in range(up.shape[1]) if i != wheel]
    return dict(declared_after_min=float(t_min[mine[0]] - onset) if mine.size else float("nan"),
                flag_down_after_min=float(t_min[down[0]] - removal) if down.size else float("nan"),
                other_wheel_declarations=int(rise[:, others].sum()))


def timeline(out: str | None) -> list[dict]:
    """The recovery campaign's runs of w2 under the current faults (large, medium; hold and
    slew; recovery on and off: fdi/studies/recovery.py's runs, diagram and scoring), and
    the time line of each hold run around the onset: per 6-s sample the physics residual,
    the flag and the allocation weight of w2, the pointing (from the campaign's cache: run
    ``acsflow fdi recovery`` first)."""
    from acsflow.fdi.studies import recovery as rc

    every, sweep = rc.campaign_sweep()  # the campaign's cached batch
    picks = [b for b, r in enumerate(every) if r.wheel == "w2" and r.label in (
        "current large", "current medium")]
    todo = [every[b] for b in picks]
    sw = sweep.select(picks)
    t_min = np.asarray(sweep.time_s) / 60.0
    scored = [rc.score(r, t_min, b, sw) for b, r in enumerate(todo)]
    print(rc.table(scored))
    window = (t_min >= rc.ONSET_MIN - 0.1) & (t_min <= rc.ONSET_MIN + 1.0)
    for b, r in enumerate(todo):
        if r.profile != "hold":
            continue
        print(f"\n{r.label}, hold, recovery {'on' if r.recovery else 'off'}: "
              "t (min) | residual w2 (N*m) | flag | weight | pointing (deg)")
        point = np.degrees(np.max(np.abs(sw["acs.pointing"][b]), axis=-1))
        for k in np.flatnonzero(window):
            print(f"{t_min[k]:.1f} | {sw['residual.y'][b][k, 1]:.2e} | "
                  f"{sw['flag.y'][b][k, 1]:.0f} | {sw['acs.weight'][b][k, 1]:.2f} | "
                  f"{point[k]:.3f}")
    return [dict(run=f"{s.run.label} {s.run.profile} {'on' if s.run.recovery else 'off'}",
                 declared_min=s.declared_min or float("nan"),
                 max_pointing_deg=s.max_pointing_deg or float("nan"),
                 at_declaration_deg=s.at_declaration_deg or float("nan"),
                 recovered_min=s.recovered_min or float("nan")) for s in scored]


def table(rows: list[dict]) -> str:
    keys = list(rows[0])
    fmt = [lambda v: f"{v:.3g}" if isinstance(v, float) else
           (f"{v[0]:.1f}..{v[1]:.1f}" if isinstance(v, tuple) else str(v))]
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(fmt[0](r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", choices=("compare", "pyramid", "three", "three-fdi", "timeline"))
    ap.add_argument("--out", default=None, help="folder for the results (.npz)")
    args = ap.parse_args(argv)
    if args.out:
        os.makedirs(args.out, exist_ok=True)
    rows = {"compare": compare, "pyramid": pyramid, "three": three,
            "three-fdi": lambda out: three(out, detectors=True),
            "timeline": timeline}[args.study](args.out)
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
