"""The thesis diagrams at full size: three-axis ACS over 3000 min, fault pattern F1, batch
scaling on the single axis, and the cost of Rerun streaming.

  three-axis : diagrams/acs.yaml (three PIDs, three high-fidelity wheels, coupled body),
               compiled, one thread (numba.set_num_threads(1)), 3000 min = 18M base steps.
               A probe span runs first; the full span runs when the probe predicts it will
               take under ``FULL_LIMIT_S``, otherwise it is extrapolated (marked).
  F1         : diagrams/patterns/F1.yaml (acs.yaml as a subsystem with the F1 fault rows),
               the same way.
  batch      : diagrams/axis.yaml, compiled, B = 1, 10, 100, 1000 scenarios (seed = 1..B),
               about the same number of scenario-steps at each B, and B = 1000 again at 10x
               the steps (fixed per-scenario and per-run costs amortised); scenario-steps
               per second.
               All of the machine's threads (numba's default).
  rerun      : diagrams/axis.yaml, compiled, with and without a RerunSink writing every logged
               signal to an .rrd file: (a) logging every base step (log_s = 0.01), (b) the
               default 6-s logging.

Wall times exclude compilation / cache loading (meta compile_time_s); each is a median of
``repeat`` runs unless noted.

    python benchmarks/plant.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
ACS = os.path.join(ROOT, "diagrams", "acs.yaml")
F1 = os.path.join(ROOT, "diagrams", "patterns", "F1.yaml")
AXIS = os.path.join(ROOT, "diagrams", "axis.yaml")
FULL_S = 180000.0  # 3000 min
FULL_LIMIT_S = 90.0


def plan_of(path, duration, scenarios=None):
    from acsflow.fdi.registry import REGISTRY
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram

    return resolve(load_diagram(path, REGISTRY, scenarios, duration))


def run_compiled(path, duration, scenarios=None, sinks_factory=None):
    """(run wall s excluding compile, compile/cache-load s, results)."""
    from acsflow.runtime.compiled import compiled_support, simulate_compiled
    from acsflow.runtime.scheduler import RunOptions

    plan = plan_of(path, duration, scenarios)
    blockers = compiled_support(plan)
    if blockers:
        raise RuntimeError("not compilable: " + ", ".join(blockers))
    sinks = sinks_factory(plan) if sinks_factory else ()
    with np.errstate(all="ignore"):
        res = simulate_compiled(plan, sinks, RunOptions(progress=False))
    c = res.meta.get("compile_time_s", 0.0)
    return res.meta["wall_time_s"] - c, c, res


def _threads(n):
    try:
        import numba

        old = numba.get_num_threads()
        numba.set_num_threads(n)
        return old
    except Exception:  # noqa: BLE001
        return None


def long_run(path, name, quick, log=print):
    probe_s = 600.0 if quick else 6000.0  # 10 min / 100 min
    old = _threads(1)
    try:
        run_compiled(path, 60.0)  # compile or load the cache
        walls = []
        for _ in range(1 if quick else 3):
            w, c, _ = run_compiled(path, probe_s)
            walls.append(w)
        probe = statistics.median(walls)
        sps = probe_s / 0.01 / probe
        predicted = FULL_S / 0.01 / sps
        row = dict(name=name, probe_span_s=probe_s, probe_wall_s=probe, probe_walls=walls,
                   steps_per_s=sps, compile_s=c, predicted_full_s=predicted)
        if not quick and predicted < FULL_LIMIT_S:
            w, c, res = run_compiled(path, FULL_S)
            row.update(full_wall_s=w, full_measured=True,
                       full_steps_per_s=FULL_S / 0.01 / w,
                       samples=len(res.time))
        else:
            row.update(full_wall_s=predicted, full_measured=False)
        log(f"  {name}: probe {probe_s / 60:.0f} min {probe:.3f} s ({sps:,.0f} steps/s); "
            f"3000 min {'measured' if row['full_measured'] else 'extrapolated'} "
            f"{row['full_wall_s']:.2f} s")
        return row
    finally:
        if old is not None:
            _threads(old)


def batch_scaling(quick, log=print):
    rows = []
    total = 2e5 if quick else 2e6  # scenario-steps per point
    for b, factor in ((1, 1), (10, 1), (100, 1), (1000, 1), (1000, 10)):
        steps = int(max(500, factor * total / b))
        dur = steps * 0.01
        scen = [{"seed": s + 1} for s in range(b)]
        run_compiled(AXIS, 0.1 * 60, scen)  # compile / cache load for this batch
        walls = [run_compiled(AXIS, dur, scen)[0] for _ in range(3)]
        w = statistics.median(walls)
        sps = b * steps / w
        rows.append(dict(batch=b, steps=steps, long=factor > 1, duration_s=dur, wall_s=w,
                         walls=walls,
                         scenario_steps_per_s=sps, ns_per_scenario_step=1e9 / sps))
        log(f"  B={b:5d}: {steps} steps, {w:.3f} s, {sps:,.0f} scenario-steps/s")
    base = rows[0]["scenario_steps_per_s"]
    for r in rows:
        r["speedup"] = r["scenario_steps_per_s"] / base
    return rows


def rerun_overhead(quick, log=print):
    from acsflow.runtime.streaming import RerunSink

    rows = []
    tmp = tempfile.mkdtemp(prefix="acsflow-bench-")
    cases = [("every base step (log_s = 0.01)", 60.0 if quick else 600.0, {"log_s": 0.01}),
             ("default 6-s logging", 600.0 if quick else 6000.0, {})]
    for label, dur, over in cases:
        scen = [over] if over else None
        run_compiled(AXIS, 6.0, scen)

        def sink(plan, label=label):
            return [RerunSink(plan.diagram.name, path=os.path.join(tmp, "r.rrd"))]

        plain, streamed, rrd = [], [], 0
        for _ in range(3):
            plain.append(run_compiled(AXIS, dur, scen)[0])
            w, _, res = run_compiled(AXIS, dur, scen, sink)
            streamed.append(w)
            rrd = os.path.getsize(os.path.join(tmp, "r.rrd"))
            n_samples = len(res.time) * len(res.signals)
        p, s = statistics.median(plain), statistics.median(streamed)
        rows.append(dict(case=label, duration_s=dur, without_s=p, with_s=s,
                         overhead=(s - p) / p, samples=n_samples, rrd_bytes=rrd,
                         without_walls=plain, with_walls=streamed))
        log(f"  rerun {label}: {p:.3f} s -> {s:.3f} s ({100 * (s - p) / p:+.1f} %), "
            f"{n_samples} samples, {rrd / 1e6:.1f} MB")
    return rows


def measure(quick=False, log=print):
    out = dict(notes=[])
    def long(key, path, name):
        try:
            out[key] = long_run(path, name, quick, log)
        except Exception as exc:  # noqa: BLE001
            out["notes"].append(f"{name} failed: {exc!r}")
            log(f"  {name} failed: {exc!r}")

    long("acs", ACS, "three-axis ACS (acs.yaml)")
    try:
        out["batch"] = batch_scaling(quick, log)
    except Exception as exc:  # noqa: BLE001
        out["notes"].append(f"batch scaling failed: {exc!r}")
    try:
        out["rerun"] = rerun_overhead(quick, log)
    except Exception as exc:  # noqa: BLE001
        out["notes"].append(f"rerun overhead failed: {exc!r}")
    if not os.environ.get("ACSFLOW_BENCH_SKIP_F1"):
        long("f1", F1, "fault pattern F1 (patterns/F1.yaml)")
    else:
        out["notes"].append("F1 skipped (ACSFLOW_BENCH_SKIP_F1 set)")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    res = measure(a.quick)
    for n in res["notes"]:
        print("note:", n)
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
