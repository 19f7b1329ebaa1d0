"""The measured cases of issue 26 (reliability III), run as a new user would type them.

    ACSFLOW_DATA=... .venv/bin/python benchmarks/reliability_cases.py [CASE ...]

Each case runs ``acsflow`` in a fresh process inside a scratch folder and prints the
command, its exit code, the last line it printed and, where the case is about files the
user owns, whether they changed and where the results went. Disk-full cases need a tiny
tmpfs (root only; skipped otherwise). Nothing here asserts: the tests do
(tests/runtime/test_reliability*.py); this prints the closing note's table.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ACSFLOW = [sys.executable, "-m", "acsflow"]
TIMEOUT_S = 30.0

SMALL = """\
schema: 1
diagram: small
parameters: {omega0: 25.0, k: 3.0, k2: 1.0}
blocks:
  c: {type: Constant, params: {value: $omega0}}
  g: {type: Gain, params: {k: $k}}
  h: {type: Gain, params: {k: $k2}}
connections: [c.y -> g.u, g.y -> h.u]
simulation: {dt: 0.01, duration: 20.0}
log: {every: 0.01, signals: [g.y]}
"""

sys.path.insert(0, os.path.join(ROOT, "tests", "runtime"))
from faults import own_diagram  # noqa: E402 - the tests' own-block module and diagram
from faults import own_module as own_block  # noqa: E402


def digest(path: str) -> str | None:
    if not os.path.isfile(path):
        return None
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()[:12]


def run(argv: list[str], cwd: str, timeout: float = TIMEOUT_S, env=None) -> tuple:
    env = dict(os.environ, **(env or {}))
    env.pop("ACSFLOW_DEBUG", None)
    started = time.perf_counter()
    try:
        proc = subprocess.run([*ACSFLOW, *argv], cwd=cwd, capture_output=True, text=True,
                              timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return "timeout", f"still running after {timeout:g} s (killed)", "", timeout
    lines = [ln for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
    err = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    last = (err or lines or [""])[-1]
    return proc.returncode, last, proc.stderr, time.perf_counter() - started


def show(case: str, argv: list[str], cwd: str, note=None, **kw) -> tuple:
    """Run one command; ``note()`` (called afterwards) says what happened to the files."""
    code, last, err, wall = run(argv, cwd, **kw)
    note = note() if callable(note) else note or ""
    n_err = len([ln for ln in err.splitlines() if ln.strip()])
    shown = " ".join(a if len(a) <= 60 else f"{a[:40]}...({len(a)} chars)" for a in argv)
    print(f"[{case}] acsflow {shown}\n    exit {code}, {n_err} stderr line(s), "
          f"{wall:.1f} s: {last}" + (f"\n    {note}" if note else ""))
    return code, last, err


class Tiny:
    """A 64 KiB tmpfs (root only), or None."""

    def __init__(self, folder: str):
        self.path = os.path.join(folder, "tiny")
        os.makedirs(self.path)
        ok = os.geteuid() == 0 and subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", self.path],
            capture_output=True).returncode == 0
        self.mounted = ok

    def close(self):
        if self.mounted:
            subprocess.run(["umount", self.path], capture_output=True)


def listing(folder: str) -> str:
    return ", ".join(f"{n} ({os.path.getsize(os.path.join(folder, n))} B)"
                     for n in sorted(os.listdir(folder))) or "empty"


def case1(w):
    d = os.path.join(w, "d.yaml")
    before = digest(d)
    for option in ("--out", "--rerun", "--checkpoint"):
        show("1", ["run", "d.yaml", "--quiet", option, "d.yaml"], w,
             lambda: f"d.yaml unchanged: {digest(d) == before}")
        with open(d, "w") as fh:
            fh.write(SMALL)
    show("1", ["run", "d.yaml", "--quiet", "--out", "r.npz"], w)
    show("1", ["export", "r.npz", "--out", "d.yaml"], w,
         lambda: f"d.yaml unchanged: {digest(d) == before}")
    show("1", ["plot", "r.npz", "g.y", "--out", "d.yaml"], w,
         lambda: f"d.yaml unchanged: {digest(d) == before}")


def case2(w):
    tiny = Tiny(w)
    if not tiny.mounted:
        print("[2] skipped: needs root to mount a 64 KiB tmpfs")
        return
    t = tiny.path
    try:
        long = ["--duration", "400"]  # 40,001 samples: more than the tmpfs holds
        show("2", ["run", "d.yaml", "--quiet", *long, "--rerun", f"{t}/r.rrd"], w,
             lambda: f"tiny: {listing(t)}")
        for n in os.listdir(t):
            os.unlink(os.path.join(t, n))
        show("2", ["run", "d.yaml", "--quiet", *long, "--out", f"{t}/r.npz",
                   "--checkpoint", f"{t}/r.ckpt"], w,
             lambda: f"tiny: {listing(t)}; cwd fallbacks: "
             f"{[n for n in os.listdir(w) if n.startswith('acsflow-')]}")
        for n in os.listdir(t):
            os.unlink(os.path.join(t, n))
        with open(os.path.join(t, "fill"), "wb") as fh:  # a full disk
            try:
                fh.write(b"x" * (1 << 20))
            except OSError:
                pass
        show("2", ["run", "d.yaml", "--quiet", "--out", f"{t}/r.npz"], w,
             lambda: f"tiny: {listing(t)}")
    finally:
        tiny.close()


def case3(w):
    with open(os.path.join(w, "raising.py"), "w") as fh:
        fh.write(own_block("Raising", """\
            if t > 3.0:
                raise ValueError(f"user kernel failed at t={t}")
            return (p.k * u.u,)"""))
    with open(os.path.join(w, "three.py"), "w") as fh:
        fh.write(own_block("Three", "return (u.u, 2.0 * u.u, 3.0)"))
    with open(os.path.join(w, "sneaky.py"), "w") as fh:
        fh.write(own_block("Sneaky", "return (p.k * u.u,)", 'Out("y", depends_on=())'))
    for module, block in (("raising.py", "Raising"), ("three.py", "Three"),
                          ("sneaky.py", "Sneaky")):
        path = f"{block.lower()}.yaml"
        with open(os.path.join(w, path), "w") as fh:
            fh.write(own_diagram(module, block))
        if block == "Raising":
            show("3", ["run", path, "--quiet", "--out", "raising.npz"], w,
                 lambda: f"partial file: {os.path.exists(os.path.join(w, 'raising.partial.npz'))}")
            show("3", ["run", path, "--quiet", "--backend", "interpreted", "--out",
                       "raising_i.npz"], w,
                 lambda: "partial file: "
                 f"{os.path.exists(os.path.join(w, 'raising_i.partial.npz'))}")
            continue
        show("3", ["check", path], w)
        if block == "Three":
            show("3", ["run", path, "--quiet"], w)
            show("3", ["run", path, "--quiet", "--backend", "interpreted"], w)


def case4(w):
    for i, imports in enumerate(("5", "[../../../../etc/passwd]", "[d.yaml]")):
        path = f"imp{i}.yaml"
        text = own_diagram("X", "Leak").replace("imports: [X]", f"imports: {imports}")
        with open(os.path.join(w, path), "w") as fh:
            fh.write(text)
        show("4", ["check", path], w)


def case5(w):
    outside = os.path.dirname(w)
    marker = os.path.join(w, "EVIL_RAN")
    evil = os.path.join(outside, "evil_outside.py")
    with open(evil, "w") as fh:
        fh.write(f"open({marker!r}, 'w').write('ran')\nBLOCKS = ()\n")
    sub = os.path.join(w, "sub")
    os.makedirs(sub, exist_ok=True)
    with open(os.path.join(sub, "e.yaml"), "w") as fh:
        fh.write(SMALL.replace("diagram: small",
                               f"diagram: e\nimports: [../../{os.path.basename(evil)}]"))
    for command in (["check", "sub/e.yaml"], ["graph", "sub/e.yaml", "--out", "e.png"],
                    ["run", "sub/e.yaml", "--quiet"]):
        if os.path.exists(marker):
            os.unlink(marker)
        show("5", command, w, lambda: f"module ran: {os.path.exists(marker)}")
    if os.path.exists(marker):
        os.unlink(marker)
    show("5", ["check", "sub/e.yaml", "--allow-imports"], w,
         lambda: f"module ran: {os.path.exists(marker)}")
    # a result whose manifest was edited to point at another diagram file
    show("5", ["run", "d.yaml", "--quiet", "--out", "r5.npz"], w)
    import numpy as np

    with np.load(os.path.join(w, "r5.npz"), allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    key = next(k for k in arrays if "meta" in k or "manifest" in k)
    meta = json.loads(str(arrays[key]))
    other = os.path.join(w, "other.yaml")
    with open(other, "w") as fh:
        fh.write(SMALL.replace("k: 3.0", "k: 4.0"))
    man = meta["meta"]["manifest"]
    man["diagram"]["path"] = other
    arrays[key] = np.array(json.dumps(meta))
    with open(os.path.join(w, "r5.npz"), "wb") as fh:
        np.savez(fh, **arrays)
    show("5", ["rerun", "r5.npz"], w)
    show("5", ["run", "d.yaml", "--quiet", "--out", "r5b.npz"], w)
    with open(os.path.join(w, "d.yaml"), "a") as fh:
        fh.write("# edited\n")
    show("5", ["rerun", "r5b.npz"], w)
    with open(os.path.join(w, "d.yaml"), "w") as fh:
        fh.write(SMALL)


def case6(w):
    m = os.path.join(ROOT, "models")
    fdi = os.path.join(ROOT, "diagrams", "fdi", "axis.yaml")
    show("6", ["check", fdi, "--set", f"curves={m}/yaw_linear_thresholds.npz"], w,
         "(linear curves on the ATDNN detector)")
    show("6", ["check", fdi, "--set", f"model={m}/roll.npz"], w, "(roll model on yaw)")
    show("6", ["check", fdi, "--set", f"curves={m}/roll_thresholds.npz"], w,
         "(roll curves on yaw)")
    show("6", ["check", fdi, "--set", f"curves={m}/yaw.npz"], w, "(a model as curves)")


def case7(w):
    with open(os.path.join(w, "text.npz"), "w") as fh:
        fh.write("hello\n")
    with open(os.path.join(w, "rand.npz"), "wb") as fh:
        fh.write(os.urandom(4096))
    for f in ("text.npz", "rand.npz"):
        show("7", ["info", f], w)
        show("7", ["plot", f, "g.y", "--out", "p.png"], w)
        show("7", ["export", f, "--out", "x.csv"], w)
    if not os.path.exists(os.path.join(w, "r.npz")):
        run(["run", "d.yaml", "--quiet", "--out", "r.npz"], w)
    show("7", ["export", "r.npz", "--out", "/etc/hostname/x.csv"], w)
    show("7", ["plot", "r.npz", "g.y", "--out", "/proc/x.png"], w)


def case8(w):
    values = ",".join(str(20 + i * 1e-3) for i in range(1000))
    show("8", ["run", "d.yaml", "--quiet", "--grid", f"omega0={values}", "--grid",
               f"k={values}"], w, timeout=20)
    hundred = ",".join(str(i) for i in range(100))
    show("8", ["run", "d.yaml", "--quiet", "--grid", f"omega0={hundred}", "--grid",
               f"k={hundred}", "--grid", f"k2={hundred}"], w, timeout=20)
    scen = ["schema: 1", "duration_min: 600", "scenarios:"]
    scen += [f"  - {{name: s{i}, setpoints: {{roll: [[0, 3.0]]}}}}" for i in range(10_000)]
    with open(os.path.join(w, "big.yaml"), "w") as fh:
        fh.write("\n".join(scen) + "\n")
    show("8", ["fdi", "case", "big.yaml", "--models", os.path.join(ROOT, "models"), "--out",
               os.path.join(w, "fdi")], w, timeout=20)


def case9(w):
    axis = os.path.join(ROOT, "diagrams", "axis.yaml")
    show("9", ["check", axis, "--set", "omega0=250 furlongs"], w)
    show("9", ["check", axis, "--set", "omega0=5 V"], w)
    show("9", ["check", axis, "--batch", "omega0=20,5 V,30"], w)


def case10(w):
    show("10", ["fdi", "case", "missing.yaml"], w)
    os.makedirs(os.path.join(w, ".rl.npz.lock"), exist_ok=True)
    show("10", ["run", "d.yaml", "--quiet", "--out", "rl.npz"], w)


CASES = {str(i): f for i, f in enumerate(
    (case1, case2, case3, case4, case5, case6, case7, case8, case9, case10), 1)}


def main(which: list[str]) -> None:
    os.environ.setdefault("PYTHONPATH", ROOT)
    top = tempfile.mkdtemp(prefix="acsflow-rel-")
    try:
        for name in which or list(CASES):
            w = os.path.join(top, f"case{name}", "work")
            os.makedirs(w)
            with open(os.path.join(w, "d.yaml"), "w") as fh:
                fh.write(SMALL)
            CASES[name](w)
    finally:
        shutil.rmtree(top, ignore_errors=True)


if __name__ == "__main__":
    main(sys.argv[1:])
