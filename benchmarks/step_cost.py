"""CPU ns per base step of the engines side by side: composed, fused, hand-written numba.

For each diagram (benchmarks/single_axis.yaml, diagrams/axis.yaml, diagrams/patterns/F1.yaml)
and engine (``fused``: runtime/compiled.py's whole-structure loop; ``composed``: one
function set per subsystem structure, runtime/compose_engine.py) the diagram runs once to
compile or load its build, then for a short and a long span, each ``repeat`` times, one
numba thread, batch 1. ns/step = (CPU of the long run - CPU of the short run) / (steps
between them): process CPU (user + sys, ``time.process_time``), so start-up, plan set-up
and the final write cancel and only the stepping (with the diagram's own logging) is left.
``hand-written`` is benchmarks/peers.py's fused numba RK4 loop of the single-axis model
(it keeps every step's theta and omega in memory), timed the same way. Every row gives
the best and the worst of the repeats (the machine is shared: read the best).

    NUMBA_NUM_THREADS=1 python benchmarks/step_cost.py [--quick] [--only F1,axis] [--engines fused]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DIAGRAMS = {  # name -> (path, short span s, long span s)
    "single_axis": (os.path.join(HERE, "single_axis.yaml"), 600.0, 6000.0),
    "axis": (os.path.join(ROOT, "diagrams", "axis.yaml"), 600.0, 6000.0),
    "F1": (os.path.join(ROOT, "diagrams", "patterns", "F1.yaml"), 600.0, 6000.0),
}
ENGINES = ("composed", "fused")


def _plan(path: str, duration: float):
    from acsflow.fdi.registry import REGISTRY
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram

    return resolve(load_diagram(path, REGISTRY, None, duration))


def _run(engine: str, path: str, duration: float) -> float:
    """CPU seconds of one in-process run (plan set-up included: it cancels in the difference)."""
    import numpy as np

    from acsflow.runtime.compiled import simulate_compiled
    from acsflow.runtime.compose_engine import simulate_composed
    from acsflow.runtime.scheduler import RunOptions

    simulate = simulate_composed if engine == "composed" else simulate_compiled
    started = time.process_time()
    plan = _plan(path, duration)
    with np.errstate(all="ignore"):
        simulate(plan, (), RunOptions(progress=False))
    return time.process_time() - started


def _hand_written(duration: float) -> float:
    import peers

    n = round(duration / peers.DT)
    started = time.process_time()
    peers.fused_numba(n)
    return time.process_time() - started


def per_step(timer, short: float, long: float, dt: float, repeat: int) -> list[float]:
    """ns/step of ``repeat`` (short, long) pairs of ``timer(duration)`` CPU seconds."""
    timer(short)  # compile or load the build
    steps = (long - short) / dt
    return [(timer(long) - timer(short)) / steps * 1e9 for _ in range(repeat)]


def measure(names=tuple(DIAGRAMS), engines=ENGINES, quick=False, log=print) -> list[dict]:
    rows = []
    repeat = 1 if quick else 3
    for name in names:
        path, short, long = DIAGRAMS[name]
        if quick:
            long = short + (long - short) / 4
        timers = {e: (lambda d, e=e, path=path: _run(e, path, d)) for e in engines}
        if name == "single_axis":
            timers["hand-written"] = _hand_written
        for engine, timer in timers.items():
            ns = per_step(timer, short, long, 0.01, repeat)
            rows.append(dict(diagram=name, engine=engine, ns_per_step=min(ns), all=ns))
            log(f"  {name:12s} {engine:13s} {min(ns):8.0f} ns/step (worst {max(ns):.0f}; "
                f"load {os.getloadavg()[0]:.1f})")
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one repeat, a quarter of the span")
    ap.add_argument("--only", default=",".join(DIAGRAMS), help="diagrams, comma-separated")
    ap.add_argument("--engines", default=",".join(ENGINES), help="engines, comma-separated")
    a = ap.parse_args(argv)
    sys.path.insert(0, HERE)
    import numba

    numba.set_num_threads(1)
    print(f"CPU ns per base step, one numba thread (load {os.getloadavg()[0]:.1f}):")
    measure(a.only.split(","), tuple(a.engines.split(",")), a.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
