"""Time to the first result: `acsflow run` cold (empty cache), warm, and after a rewire.

    python benchmarks/first_result.py [--quick] [--json out.json]

Each row is one `acsflow run DIAGRAM --duration D` in a new process with
``ACSFLOW_CACHE`` pointed at a fresh directory (cold), then again once the background build
has finished (warm), then on a copy of the diagrams with one connection changed (rewire:
the sensor bypassed), in the same cache: what the rewire did not touch is built already
(the composed build's structures), the rest is cold. ``--backend auto`` (the default)
picks the tier; a cold ``--backend compiled`` row gives the blocking compile. Wall time
and the process's CPU time (user + sys) are both reported: the machine is shared. The
background build's own CPU is not in the process's (it is another session); its wall time
is in the ``background`` column (from the run's start to its ``.ok`` marker).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ACSFLOW = os.path.join(os.path.dirname(sys.executable), "acsflow")
REWIRES = {"axis.yaml": ("sensor.y -> error.b", "body.angle -> error.b"),
           "acs.yaml": ("sensor.y -> error_split.u", "body.error -> error_split.u")}
"""One connection changed per diagram (the ideal sensor bypassed); F1 uses acs.yaml."""


LOGS = {"axis.yaml": "wheel/*.*", "acs.yaml": "wheel_roll/*.*",
        "patterns/F1.yaml": "acs/wheel_roll/*.*"}
"""The signals a ``--log`` row adds to what the diagram logs (a subsystem's every output)."""


def _run(path, duration, cache, backend="auto", extra=(), env=None):
    """(wall s, CPU s, engine line, the run's summary ``done:`` line) of one acsflow run in
    a new process (``env``: variables added to this one's); CPU is its user + sys with the
    helper processes it waits for (a background build is a session of its own, not in it)."""
    env = dict(os.environ, ACSFLOW_CACHE=cache, **(env or {}))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    # not --quiet: the progress output carries auto's one-line choice
    proc = subprocess.run([ACSFLOW, "run", path, "--duration", str(duration),
                           "--backend", backend, *extra], env=env, capture_output=True,
                          text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode:
        raise RuntimeError(proc.stderr[-2000:])
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    lines = (proc.stderr + proc.stdout).replace("\r", "\n").splitlines()
    note = next((ln for ln in lines if "backend auto" in ln), "")
    done = next((ln[ln.index("done: "):] for ln in lines if "done: " in ln), "")
    return wall, cpu, note.replace("acsflow: backend auto: ", ""), done


def _engine(done: str) -> str:
    """'composed, compile 0.46 s, structure 9892fa22011b' from a ``done:`` line."""
    at = done.find(" wall (")
    return done[at + len(" wall ("):done.rfind(")")] if at >= 0 else done


def _wait_build(cache, t0, timeout=1800):
    """Seconds from t0 until a .ok marker appears in the cache (the background build)."""
    folder = os.path.join(cache, "compiled")
    while time.perf_counter() - t0 < timeout:
        if os.path.isdir(folder) and any(f.endswith(".ok") for f in os.listdir(folder)) \
                and not any(f.endswith(".building") for f in os.listdir(folder)):
            return time.perf_counter() - t0
        time.sleep(0.5)
    return None


def _rewired(tmp):
    """A copy of diagrams/ with one connection changed in axis.yaml and acs.yaml."""
    copy = os.path.join(tmp, "diagrams")
    shutil.copytree(os.path.join(ROOT, "diagrams"), copy)
    os.symlink(os.path.join(ROOT, "models"), os.path.join(tmp, "models"))  # F1's observers
    for name, (old, new) in REWIRES.items():
        path = os.path.join(copy, name)
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        assert old in text, (name, old)
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text.replace(old, new))
    return copy


def measure(cases, log=print, variants=("as is", "rewired")):
    rows = []
    with tempfile.TemporaryDirectory(prefix="acsflow-compile-") as tmp:
        rewired = _rewired(tmp)
        for name, duration in cases:
            cache = tempfile.mkdtemp(dir=tmp)  # the rewired run meets the as-is run's builds
            for label, folder in (("as is", os.path.join(ROOT, "diagrams")),
                                  ("rewired", rewired)):
                if label not in variants:
                    continue
                path = os.path.join(folder, name)
                t0 = time.perf_counter()
                cold = _run(path, duration, cache)
                background = _wait_build(cache, t0)
                warm = _run(path, duration, cache)
                row = dict(diagram=name, variant=label, duration_s=duration,
                           cold_wall_s=cold[0], cold_cpu_s=cold[1], cold_choice=cold[2],
                           cold_engine=_engine(cold[3]), background_s=background,
                           warm_wall_s=warm[0], warm_cpu_s=warm[1], warm_choice=warm[2],
                           warm_engine=_engine(warm[3]))
                if label == "as is":
                    logged = _run(path, duration, cache, extra=("--log", LOGS[name]))
                    row.update(log=LOGS[name], log_wall_s=logged[0], log_cpu_s=logged[1],
                               log_engine=_engine(logged[3]))
                    _wait_build(cache, time.perf_counter())  # its background build, if any
                    blocking = _run(path, duration, tempfile.mkdtemp(dir=tmp), "compiled")
                    row.update(compiled_cold_wall_s=blocking[0], compiled_cold_cpu_s=blocking[1])
                rows.append(row)
                log(json.dumps(row))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="axis.yaml only")
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    cases = [("axis.yaml", 120.0)]
    if not args.quick:
        cases += [("acs.yaml", 120.0), ("patterns/F1.yaml", 180000.0)]
    rows = measure(cases)
    out = out_cost(repeat=2) if args.quick else out_cost()  # 6000 s against 600 s: noise at load
    print(json.dumps(out))
    own = own_block(2000.0, 2) if args.quick else own_block()
    print(json.dumps(own))
    start = startup()
    print(json.dumps(start))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(dict(rows=rows, out=out, own=own, startup=start), fh, indent=1)
    return dict(rows=rows, out=out, own=own, startup=start)


def startup(repeat: int = 3) -> dict:
    """What a run costs before its first step: ``acsflow run diagrams/axis.yaml --duration
    0.01 --quiet --out F.npz`` (one step in Python, no compile: background builds off), a
    new process each, best CPU and wall of ``repeat``; *cold* in a fresh cache each time,
    *warm* on a cache that holds the parsed unit definitions."""
    path = os.path.join(ROOT, "diagrams", "axis.yaml")
    with tempfile.TemporaryDirectory(prefix="acsflow-start-") as tmp:
        kw = dict(extra=("--quiet", "--out", os.path.join(tmp, "r.npz")),
                  env={"ACSFLOW_BACKGROUND_BUILD": "0"})
        cold = [_run(path, 0.01, tempfile.mkdtemp(dir=tmp), **kw) for _ in range(repeat)]
        warm_cache = tempfile.mkdtemp(dir=tmp)
        _run(path, 0.01, warm_cache, **kw)
        warm = [_run(path, 0.01, warm_cache, **kw) for _ in range(repeat)]
    return dict(cold_wall_s=min(r[0] for r in cold), cold_cpu_s=min(r[1] for r in cold),
                warm_wall_s=min(r[0] for r in warm), warm_cpu_s=min(r[1] for r in warm),
                engine=_engine(warm[0][3]))


def out_cost(long_s: float = 60000.0, short_s: float = 6000.0, repeat: int = 3) -> dict:
    """Every-step logging to ``--out``, end to end: ``acsflow run benchmarks/single_axis.yaml
    --backend compiled --quiet --out F.npz`` for ``short_s`` and ``long_s`` (warm, a new
    process each, best CPU of ``repeat``), the difference per step (start-up cancels) against
    the hand-written numba loop (peers.py), which keeps its trajectory in memory."""
    import peers

    path = os.path.join(ROOT, "benchmarks", "single_axis.yaml")
    with tempfile.TemporaryDirectory(prefix="acsflow-out-") as tmp:
        cache = os.path.join(tmp, "cache")
        target = os.path.join(tmp, "r.npz")
        extra = ("--quiet", "--out", target)
        _run(path, short_s, cache, "compiled", extra)  # the build, then warm runs only
        cpu = {d: min(_run(path, d, cache, "compiled", extra)[1] for _ in range(repeat))
               for d in (short_s, long_s)}
        size = os.path.getsize(target)
    steps = (long_s - short_s) / peers.DT
    peers.fused_numba(10)  # compiled before timing
    loop = {}
    for d in (short_s, long_s):
        n = int(round(d / peers.DT))
        best = None
        for _ in range(repeat):
            c0 = time.process_time()
            peers.fused_numba(n)
            best = min(best or 1e9, time.process_time() - c0)
        loop[d] = best
    ns = 1e9 * (cpu[long_s] - cpu[short_s]) / steps
    numba_ns = 1e9 * (loop[long_s] - loop[short_s]) / steps
    return dict(short_s=short_s, long_s=long_s, repeat=repeat, cpu_short_s=cpu[short_s],
                cpu_long_s=cpu[long_s], file_bytes=size, ns_per_step=ns,
                numba_ns_per_step=numba_ns, ratio=ns / numba_ns)




def own_lag_module() -> str:
    """The source of a block module of one's own holding ``MyLag``: FirstOrderLag's class
    text (its kernels, the same math) under another name, outside the package."""
    import inspect

    from acsflow.blocks.continuous import FirstOrderLag

    body = inspect.getsource(FirstOrderLag).replace("class FirstOrderLag(", "class MyLag(", 1)
    return ('"""FirstOrderLag\'s kernels as a block of one\'s own (first_result.own_block)."""\n'
            "from acsflow.blocks._core import Block, In, Out, Param, Rate, ShapeOf, StateVar\n"
            f"\n\n{body}\n\nBLOCKS = (MyLag,)\n")


def own_block(span_s: float = 20000.0, repeat: int = 4) -> dict:
    """A block of one's own against the library block of the same math: single_axis.yaml
    with its FirstOrderLag replaced by ``MyLag`` (imported by path, :func:`own_lag_module`). The
    line ``auto`` ends the own block's cold run with (a new process: its background build
    and the switch), then CPU ns/step of both fused loops in this process (cached builds,
    one thread, best of ``repeat``, interleaved: start-up noise at load left out)."""
    from acsflow import api
    from acsflow.runtime.compiled import simulate_compiled

    with tempfile.TemporaryDirectory(prefix="acsflow-own-") as tmp:
        with open(os.path.join(ROOT, "benchmarks", "single_axis.yaml"), encoding="utf-8") as fh:
            text = fh.read()
        with open(os.path.join(tmp, "mylag.py"), "w", encoding="utf-8") as fh:
            fh.write(own_lag_module())
        own = os.path.join(tmp, "own.yaml")
        with open(own, "w", encoding="utf-8") as fh:
            fh.write(text.replace("type: FirstOrderLag", "type: MyLag").replace(
                "schema: 1\n", "schema: 1\nimports: [mylag.py]\n", 1))
        cache = os.path.join(tmp, "cache")
        cold = _run(own, 600.0, cache)  # auto, cold: the tier and its background build
        _wait_build(cache, time.perf_counter())
        again = _run(own, 600.0, cache)
        saved = os.environ.get("ACSFLOW_CACHE")
        os.environ["ACSFLOW_CACHE"] = cache
        try:
            plans = {"own": api.load(own).plan(span_s), "library": api.load(
                os.path.join(ROOT, "benchmarks", "single_axis.yaml")).plan(span_s)}
            for plan in plans.values():
                simulate_compiled(plan)  # built or loaded before timing
            best = {}
            for _ in range(repeat):
                for name, plan in plans.items():
                    c0 = time.process_time()
                    simulate_compiled(plan)
                    best[name] = min(best.get(name, 1e9), time.process_time() - c0)
        finally:
            if saved is None:
                os.environ.pop("ACSFLOW_CACHE")
            else:
                os.environ["ACSFLOW_CACHE"] = saved
    ns = {k: 1e9 * v / (span_s / 0.01) for k, v in best.items()}
    return dict(cold_choice=cold[2], cold_engine=_engine(cold[3]),
                warm_engine=_engine(again[3]), span_s=span_s, own_ns=ns["own"],
                library_ns=ns["library"], ratio=ns["own"] / ns["library"])

def render(result) -> list[str]:
    """The markdown section for docs/performance.md (``result``: what :func:`main` returns)."""
    rows = result["rows"] if isinstance(result, dict) else result

    def s(x):
        return "-" if x is None else f"{x:.1f} s"

    out = ["## First result: compile latency (cold, warm, rewired)", "",
           "`benchmarks/first_result.py`: one `acsflow run DIAGRAM --duration D` per "
           "cell, a new process each, `ACSFLOW_CACHE` a fresh directory for *cold*; *warm* "
           "after the background build finished; *rewired* = one connection changed (`sensor.y` "
           "bypassed) in the same cache: what it did not touch is built. `--backend auto` "
           "picked the engine (column *picked*). *background* = from the cold run's start "
           "until its background "
           "build was in the cache. *compiled, cold* = `--backend compiled` on an empty cache "
           "(the blocking numba build, the former default). CPU = the process's user + sys "
           "(the background build's CPU is in its own process); the machine is shared, so "
           "wall times are inflated by the load given above.", "",
           "| diagram | D | variant | cold wall | cold CPU | picked (cold) | background | "
           "warm wall | warm CPU | compiled, cold: wall / CPU |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        blocking = (f"{s(r['compiled_cold_wall_s'])} / {s(r['compiled_cold_cpu_s'])}"
                    if "compiled_cold_wall_s" in r else "-")
        picked = r["cold_choice"].split(" (")[0]
        out.append(f"| {r['diagram']} | {r['duration_s']:g} s | {r['variant']} | "
                   f"{s(r['cold_wall_s'])} | {s(r['cold_cpu_s'])} | {picked} | "
                   f"{s(r['background_s'])} | {s(r['warm_wall_s'])} | {s(r['warm_cpu_s'])} | "
                   f"{blocking} |")
    out += ["", "*Engine* = what the run's closing line says stepped it (and its compile, cache "
            "load or wait). The `--log` column: the as-is run once more, warm, with `--log "
            "GLOB` added (a logged signal more: the fused loop's key changes, the composed "
            "glue's does not).", "",
            "| diagram | cold: engine | warm: engine | `--log` | `--log`: wall / CPU, engine |",
            "|---|---|---|---|---|"]
    for r in rows:
        if "log" in r:
            out.append(f"| {r['diagram']} | {r['cold_engine']} | {r['warm_engine']} | "
                       f"`{r['log']}` | {s(r['log_wall_s'])} / {s(r['log_cpu_s'])}, "
                       f"{r['log_engine']} |")
    o = result.get("out") if isinstance(result, dict) else None
    if o:
        out += ["", "Every-step logging to `--out`, end to end (`out_cost`): `acsflow run "
                f"benchmarks/single_axis.yaml --duration D --backend compiled --quiet --out "
                f"F.npz`, D = {o['short_s']:g} s and {o['long_s']:g} s, warm, best CPU of "
                f"{o.get('repeat', 3)}, "
                "the difference per step (start-up cancels); the hand-written numba loop "
                "(peers.py) keeps its trajectory in memory.", "",
                "| CPU, short / long | file | acsflow ns/step, write included | hand-written "
                "numba ns/step | ratio (goal <= 1.5x) |", "|---|---|---|---|---|",
                f"| {s(o['cpu_short_s'])} / {s(o['cpu_long_s'])} | "
                f"{o['file_bytes'] / 1e6:.0f} MB | {o['ns_per_step']:.0f} | "
                f"{o['numba_ns_per_step']:.0f} | {o['ratio']:.2f}x |"]
    b = result.get("own") if isinstance(result, dict) else None
    if b:
        out += ["", "A block of one's own (`own_block`): single_axis.yaml with its FirstOrderLag "
                "replaced by the same kernels in a file beside the diagram (`imports:`). Cold "
                f"`auto` (600 s): {b['cold_choice'].split(' (')[0]}, `{b['cold_engine']}`; "
                f"the next run: `{b['warm_engine']}`. The fused loops in one process, "
                f"{b['span_s']:g} s, one thread, best CPU of 4, every step logged: own block "
                f"{b['own_ns']:.0f} ns/step, library block {b['library_ns']:.0f}: "
                f"**{b['ratio']:.2f}x** (goal <= 1.2x)."]
    st = result.get("startup") if isinstance(result, dict) else None
    if st:
        out += ["", "Start-up (`startup`): `acsflow run diagrams/axis.yaml --duration 0.01 "
                "--quiet --out F.npz`, one step in Python (background builds off), best of 3 "
                "new processes; *warm*: the cache holds the parsed unit definitions.", "",
                "| cache | wall | CPU | engine |", "|---|---|---|---|"]
        out += [f"| {k} | {st[k + '_wall_s']:.2f} s | {st[k + '_cpu_s']:.2f} s | "
                f"{st['engine']} |" for k in ("cold", "warm")]
    return out + [""]


if __name__ == "__main__":
    main()
