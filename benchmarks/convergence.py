"""Step-size convergence of the 6-s sampled reaction torque (torque_avg) of diagrams/axis.yaml.

A +5 deg step on the yaw axis, trimmed start, random disturbance on (same draws at every dt:
the disturbance is held 0.1 s whatever the step). For each base step dt the table gives the
largest difference of the 6-s averaged torque from the finest run, in % of its range, and from
the next finer run. Usage: python benchmarks/convergence.py [--duration S] [--backend B]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STEPS = (0.02, 0.01, 0.005, 0.0025)


def torque_avg(dt: float, duration: float, backend: str = "interpreted") -> np.ndarray:
    from acsflow.blocks.registry import REGISTRY
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram
    from acsflow.runtime.scheduler import RunOptions, simulate

    scen = [{"dt": dt, "setpoint_deg": 5.0, "seed": 3}]
    plan = resolve(load_diagram(os.path.join(ROOT, "diagrams", "axis.yaml"), REGISTRY, scen,
                                duration))
    run = simulate
    if backend == "compiled":
        from acsflow.runtime.compiled import compiled_support, simulate_compiled

        if not compiled_support(plan):
            run = simulate_compiled
    return run(plan, (), RunOptions(progress=False))["torque_avg.y"][:, 0]


def table(duration: float, backend: str) -> list[tuple[float, float, float, float]]:
    runs = {}
    for dt in STEPS:
        t0 = time.perf_counter()
        runs[dt] = (torque_avg(dt, duration, backend), time.perf_counter() - t0)
    finest = runs[STEPS[-1]][0]
    span = float(np.ptp(finest))
    rows = []
    for i, dt in enumerate(STEPS):
        y, wall = runs[dt]
        vs_finest = float(np.max(np.abs(y - finest))) / span * 100
        vs_next = (float(np.max(np.abs(y - runs[STEPS[i + 1]][0]))) / span * 100
                   if i + 1 < len(STEPS) else float("nan"))
        rows.append((dt, vs_finest, vs_next, wall))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=120.0, help="simulated seconds")
    ap.add_argument("--backend", choices=("interpreted", "compiled"), default="interpreted")
    args = ap.parse_args()
    rows = table(args.duration, args.backend)
    print(f"axis.yaml, +5 deg step, {args.duration:g} s, torque_avg every 6 s "
          f"({args.backend}); differences in % of the torque_avg range")
    print("| dt (s) | vs dt = 0.0025 | vs dt/2 | wall (s) |")
    print("|---|---|---|---|")
    for dt, a, b, wall in rows:
        print(f"| {dt:g} | {a:.4f} % | {b:.4f} % | {wall:.1f} |")


if __name__ == "__main__":
    main()
