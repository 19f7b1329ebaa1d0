"""The performance benchmarks (peers, plant, first_result, step_cost) -> docs/performance.md.

    python benchmarks/run.py --out docs/performance.md          # full (about 10-20 min)
    python benchmarks/run.py --quick --out /tmp/perf.md         # a fast subset (~2 min)

The document records the machine (CPU model, cores, load average before and after), the
Python and package versions, every table, and the performance targets, each marked
met / not met with its number. Raw numbers go to ``<out>.json`` next to it.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import time
from importlib import metadata

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import first_result  # noqa: E402
import peers  # noqa: E402
import plant  # noqa: E402
import step_cost  # noqa: E402

PACKAGES = ("acsflow", "numpy", "scipy", "numba", "llvmlite", "control", "networkx",
            "rerun-sdk", "bdsim", "pathsim")


def machine() -> dict:
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = os.cpu_count()
    versions = {}
    for p in PACKAGES:
        try:
            versions[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            versions[p] = "not installed"
    return dict(cpu=cpu, cores=os.cpu_count(), usable_cores=affinity,
                python=platform.python_version(), platform=platform.platform(),
                versions=versions, load=os.getloadavg())


def _git() -> str:
    try:
        import subprocess

        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE,
                              capture_output=True, text=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "runtime", "blocks"],
                               cwd=HERE, capture_output=True, text=True).stdout.strip()
        return head + (" (runtime/blocks with uncommitted changes)" if dirty else "")
    except Exception:  # noqa: BLE001
        return "unknown"


def fmt_s(x):
    if x is None:
        return "-"
    if x < 1e-3:
        return f"{x * 1e6:.0f} us"
    if x < 1:
        return f"{x * 1e3:.1f} ms"
    if x < 120:
        return f"{x:.2f} s"
    return f"{x:,.0f} s ({x / 60:.0f} min)"


GENERATED = "## Machine"
"""The heading from which on docs/performance.md is written by this script: the sessions'
hand-written sections before it are kept."""


def kept_part(path: str) -> str:
    """What comes before :data:`GENERATED` in the document at ``path`` (its title and the
    hand-written sections), or a title when there is no such document."""
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError:
        return "# Performance\n\n"
    at = text.find("\n" + GENERATED + "\n")
    return text[:at + 1] if at >= 0 else "# Performance\n\n"


def mark(ok):
    return "**met**" if ok else "**not met**"


def render(m, pr, pl, quick, elapsed, load_after) -> str:
    L = []
    w = L.append
    w(GENERATED)
    w("")
    w("Written by `benchmarks/run.py`" + (" --quick (a fast subset: shorter spans, fewer"
                                         " repeats)" if quick else "") +
      f" on {datetime.date.today().isoformat()} in {elapsed / 60:.1f} min; `make bench` "
      "regenerates this section and the ones after it (what comes before it is kept). Raw "
      "numbers: `performance.json` next to this file when written there.")
    w("")
    w(f"- CPU: {m['cpu']}, {m['cores']} logical cores ({m['usable_cores']} usable)")
    la, lb = m["load"], load_after
    w(f"- load average (1, 5, 15 min) before: {la[0]:.2f}, {la[1]:.2f}, {la[2]:.2f}; "
      f"after: {lb[0]:.2f}, {lb[1]:.2f}, {lb[2]:.2f} (other jobs share this machine; "
      "a load near or above the core count inflates every wall time)")
    w(f"- Python {m['python']} on {m['platform']}")
    w("- packages: " + ", ".join(f"{k} {v}" for k, v in m["versions"].items()))
    w(f"- acsflow at git {_git()}")
    w("")

    # ---------------- targets
    rows = pr["rows"]
    by = {}
    for r in rows:
        by.setdefault(r["name"], []).append(r)

    def best(name):
        rs = by.get(name, [])
        return max(rs, key=lambda r: r["span_s"]) if rs else None

    comp, numb = best("acsflow compiled"), best("hand-written numba (scalar)")
    targets = []
    if comp and numb:
        ratio = numb["steps_per_s"] / comp["steps_per_s"]
        targets.append(("compiled within 1.5x of hand-written numba (single-axis loop, "
                        f"{comp['span_s']:.0f} s)", ratio <= 1.5,
                        f"{ratio:.2f}x ({comp['ns_per_step']:.0f} vs "
                        f"{numb['ns_per_step']:.0f} ns/step)"))
    for peer in ("PathSim 0.27 (RK4)", "python-control 0.10 (solve_ivp, fixed RK4)",
                 "python-control 0.10 (adaptive RK45)"):
        p = best(peer)
        if comp and p:
            f = comp["steps_per_s"] / p["steps_per_s"]
            targets.append((f">= 100x faster than {peer}", f >= 100,
                            f"{f:,.0f}x (per step of the dt grid)"))
        elif comp:
            targets.append((f">= 100x faster than {peer}", False, "not measured"))
    acs = pl.get("acs")
    if acs:
        how = "measured" if acs.get("full_measured") else "extrapolated from " \
            f"{acs['probe_span_s'] / 60:.0f} min"
        targets.append(("3000-min three-axis run < 15 s on one core", acs["full_wall_s"] < 15,
                        f"{acs['full_wall_s']:.2f} s ({how})"))
    batch = pl.get("batch")
    if batch:
        short, long_ = (next(r for r in batch if r["batch"] == 1000 and r.get("long") is k)
                        for k in (False, True))
        targets.append(("B = 1000 >= 1.8x single-scenario throughput per scenario-step (2 cores)",
                        long_["speedup"] >= 1.8,
                        f"{long_['speedup']:.2f}x at {long_['steps']:,} steps per scenario; "
                        f"{short['speedup']:.2f}x at {short['steps']:,} (fixed per-scenario "
                        "and per-run costs)"))
    rr = pl.get("rerun")
    if rr:
        worst = max(rr, key=lambda r: r["overhead"])
        targets.append(("Rerun streaming < 10 % overhead", worst["overhead"] < 0.10,
                        "; ".join(f"{r['case']}: {100 * r['overhead']:+.1f} %" for r in rr)))
    w("## Targets")
    w("")
    w("| target | status | number |")
    w("|---|---|---|")
    for t, ok, num in targets:
        w(f"| {t} | {mark(ok)} | {num} |")
    w("")

    # ---------------- peers
    w("## Single-axis loop: acsflow and its peers")
    w("")
    w("`benchmarks/single_axis.yaml`: setpoint step 0 -> 5 deg; PID K_d (s + 0.1)(s + 0.01)/s, "
      "|K_d| = 700 (kd = -700 in acsflow's sign convention: F_w carries the minus sign), "
      "derivative on the measured body rate; wheel -G_d k_t J s/(J s + tau_v) (G_d 0.19, "
      "k_t 0.029, J 0.0077, tau_v 3.84e-4) built as -G_d k_t (u - lag(u)) with a FirstOrderLag "
      "of tau_s = J/tau_v; body 1/(I s^2), I = 22; command clipped to +-5 V; RK4, dt = 0.01 s. "
      "Every row logs the body angle every step and integrates with classic RK4 at dt except "
      "the adaptive RK45 row. How each peer was built: `benchmarks/peers.py` docstring.")
    w("")
    w(f"Wall times are medians of {pr['repeat']} runs (3 for the slow peers), excluding "
      "compilation (acsflow compiled: numba cache load excluded too; hand-written numba "
      f"compiles in {pr['numba_compile_s']:.2f} s). Rows marked *extrapolated* ran the "
      "short span shown and give 600 s / 6000 s at their measured steps/s. "
      "\"x numba\" is the hand-written numba loop's steps/s over the row's (at the same span, "
      "or numba's longest span for extrapolated rows). Max |d theta| is against the "
      "hand-written numba trajectory over the span run.")
    w("")
    w("| implementation | span run | wall (span) | steps/s | ns/step | x numba | "
      "600 s | 6000 s | max abs d theta (rad) | note |")
    w("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ex = " *(extrapolated)*" if r["extrapolated"] else ""
        w600 = fmt_s(r["wall_600"]) + (ex if r["extrapolated"] or r["span_s"] != 600 else "")
        w6000 = fmt_s(r["wall_6000"]) + (ex if r["extrapolated"] or r["span_s"] != 6000 else "")
        if not r["extrapolated"]:
            w600 = fmt_s(r["wall_s"]) if r["span_s"] == 600 else "-"
            w6000 = fmt_s(r["wall_s"]) if r["span_s"] == 6000 else "-"
        w(f"| {r['name']} | {r['span_s']:.0f} s | {fmt_s(r['wall_s'])} | "
          f"{r['steps_per_s']:,.0f} | {r['ns_per_step']:,.0f} | {r['vs_numba']:,.1f} | "
          f"{w600} | {w6000} | {r['max_diff_rad']:.1e} | {r['note']} |")
    w("")
    w("What was measured for python-control: the loop as `control.interconnect` of a linear "
      "PID (`ss`, state = integral of e, inputs r, theta, omega), a static `nlsys` clip, the "
      "wheel (`tf`) and the body (`ss`), simulated with `input_output_response` on the "
      "0.01-s grid (t_eval = the grid, input r held at 5 deg). *fixed RK4*: "
      "`solve_ivp_method=FixedRK4` (a 40-line scipy `OdeSolver` in peers.py: classic RK4 at "
      "first_step = dt, so every grid step is one RK4 step, four RHS calls) - the same "
      "integrator and step as every other row. *adaptive RK45*: `solve_ivp_method='RK45'` "
      "with scipy's default rtol 1e-3, atol 1e-6; it takes far fewer, larger steps "
      "(dense output on the grid), so its steps/s counts grid points per second, not "
      "integrator steps, and its trajectory differs by the RK45 tolerance. bdsim (always "
      "solve_ivp) used the same FixedRK4 solver via `solver_args`.")
    w("")
    for n in pr["notes"]:
        w(f"- not measured: {n}")
    if pr["notes"]:
        w("")

    # ---------------- first result
    if pl.get("first_result"):
        L.extend(first_result.render(pl["first_result"]))

    # ---------------- plant
    w("## Thesis diagrams")
    w("")
    w("Compiled backend, one thread (`numba.set_num_threads(1)`), dt = 0.01 s; the wall "
      "excludes compilation / cache load. A probe span runs first (median of 3 unless "
      "--quick); the full 3000 min (18M steps) runs when the probe predicts under "
      f"{plant.FULL_LIMIT_S:.0f} s, otherwise it is extrapolated.")
    w("")
    w("| diagram | probe span | probe wall | steps/s | ns/step | 3000 min | compile / cache load |")
    w("|---|---|---|---|---|---|---|")
    for key in ("acs", "f1"):
        r = pl.get(key)
        if not r:
            continue
        full = fmt_s(r["full_wall_s"]) + ("" if r["full_measured"] else " *(extrapolated)*")
        w(f"| {r['name']} | {r['probe_span_s'] / 60:.0f} min | {fmt_s(r['probe_wall_s'])} | "
          f"{r['steps_per_s']:,.0f} | {1e9 / r['steps_per_s']:,.0f} | {full} | "
          f"{fmt_s(r['compile_s'])} |")
    w("")
    if batch:
        w("### Batch scaling (diagrams/axis.yaml, `--batch seed=1..B`)")
        w("")
        w("Compiled backend with numba's default threads (all cores); about the same number "
          "of scenario-steps per row, the last B = 1000 row 10x that (fixed per-scenario and "
          "per-run costs amortised); median of 3.")
        w("")
        w("| B | steps | wall | scenario-steps/s | ns per scenario-step | x B = 1 |")
        w("|---|---|---|---|---|---|")
        for r in batch:
            w(f"| {r['batch']} | {r['steps']:,} | {fmt_s(r['wall_s'])} | "
              f"{r['scenario_steps_per_s']:,.0f} | {r['ns_per_scenario_step']:,.0f} | "
              f"{r['speedup']:.1f} |")
        w("")
    if rr:
        w("### Rerun streaming (diagrams/axis.yaml, every logged signal to an .rrd file)")
        w("")
        w("Same run without sinks and with a `RerunSink` (columnar `send_columns`, one call "
          "per signal per chunk); median of 3 each.")
        w("")
        w("| logging | span | samples streamed | without | with | overhead | .rrd size |")
        w("|---|---|---|---|---|---|---|")
        for r in rr:
            w(f"| {r['case']} | {r['duration_s']:.0f} s | {r['samples']:,} | "
              f"{fmt_s(r['without_s'])} | {fmt_s(r['with_s'])} | {100 * r['overhead']:+.1f} % | "
              f"{r['rrd_bytes'] / 1e6:.1f} MB |")
        w("")
    sc = pl.get("step_cost")
    if sc:
        w("### Step cost: composed, fused and hand-written loops side by side")
        w("")
        w("`benchmarks/step_cost.py`: CPU ns per base step, one numba thread, the difference "
          "of a long and a short run of each engine (start-up and compile cancel); best of "
          "the repeats, the worst beside it.")
        w("")
        w("| diagram | engine | ns/step | worst |")
        w("|---|---|---|---|")
        for r in sc:
            w(f"| {r['diagram']} | {r['engine']} | {r['ns_per_step']:.0f} | {max(r['all']):.0f} |")
        w("")
    for n in pl["notes"]:
        w(f"- not measured: {n}")
    w("")
    w("`benchmarks/convergence.py` (integrator convergence) is separate and not timed here.")
    w("")
    return "\n".join(L)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(os.path.dirname(HERE), "docs",
                                                  "performance.md"))
    ap.add_argument("--quick", action="store_true", help="a fast subset")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    m = machine()
    print(f"machine: {m['cpu']}, {m['cores']} cores, load {m['load']}")
    print("single-axis loop and peers:")
    pr = peers.measure(a.quick)
    print("thesis diagrams:")
    pl = plant.measure(a.quick)
    print("first result (cold, warm, rewired):")
    pl["first_result"] = first_result.main(["--quick"] if a.quick else [])
    print("step cost (composed, fused, hand-written; one thread):")
    import numba

    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    pl["step_cost"] = step_cost.measure(quick=a.quick)
    numba.set_num_threads(threads)
    elapsed = time.perf_counter() - t0
    text = render(m, pr, pl, a.quick, elapsed, os.getloadavg())
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    text = kept_part(a.out) + text
    with open(a.out, "w") as f:
        f.write(text)
    with open(os.path.splitext(a.out)[0] + ".json", "w") as f:
        json.dump(dict(machine=m, peers=pr, plant=pl, quick=a.quick), f, indent=1,
                  default=float)
    print(f"wrote {a.out} ({elapsed:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
