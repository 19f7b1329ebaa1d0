"""Batched simulation of many scenarios of one diagram, cached on disk by what defines them.

The FDI studies (thresholds, tables, robustness, campaigns) simulate hundreds of scenarios
of diagrams/setpoint.yaml or acs.yaml. :func:`simulate` runs them as one batched run (the
compiled backend, a progress bar) and keeps only the logged signals the study needs, as
(B, T[, 3]) float arrays without the t = 0 sample (fdi/signals.py). The cache file is keyed
by the diagram's text (and every subsystem and data file it names), the sources of blocks/,
runtime/ and fdi/observers/ (CODE_FOLDERS), the overrides and the files they name, the
duration and the signal list, so editing a diagram or a kernel simulates again; ``refresh``
forces it.
"""

from __future__ import annotations

import glob
import hashlib
import json
import os
import re
import sys
import time

import numpy as np

from acsflow.fdi.signals import Sweep
from acsflow.runtime.manifest import REPO

CACHE_DIR = os.environ.get("ACSFLOW_DATA") or os.path.join(REPO, "out", "data")
"""Where simulated data (sweeps, training sets) are cached: $ACSFLOW_DATA, else out/data."""


def _diagram_hash(diagram: str) -> str:
    """Hash of the diagram file, of every subsystem file it includes (``type: X.yaml``),
    recursively, and of every data file (``.npz``) they name."""
    h, todo, seen = hashlib.sha256(), [os.path.abspath(diagram)], set()
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        with open(path, "rb") as fh:
            text = fh.read()
        h.update(text)
        for name in re.findall(rb"([\w./-]+\.yaml)", text):  # subsystems, $detector files
            sub = os.path.normpath(os.path.join(os.path.dirname(path), name.decode()))
            if os.path.isfile(sub):
                todo.append(sub)
        for name in re.findall(rb"([\w./-]+\.npz)", text):  # file parameters (models, curves)
            data = os.path.normpath(os.path.join(os.path.dirname(path), name.decode()))
            if os.path.isfile(data):
                with open(data, "rb") as fh:
                    h.update(fh.read())
    return h.hexdigest()


def _files_hash(cases: list[dict]) -> str:
    """Hash of the files (diagrams, models, curves) that the overrides name by absolute path."""
    h = hashlib.sha256()
    for path in sorted({v for c in cases for v in c.values()
                        if isinstance(v, str) and os.path.isabs(v)}):
        h.update(path.encode())
        if os.path.isfile(path):
            h.update(_diagram_hash(path).encode() if path.endswith(".yaml") else
                     open(path, "rb").read())
    return h.hexdigest()


CODE_FOLDERS = ("blocks", "runtime", os.path.join("fdi", "observers"))
"""Where the simulated code lives: the block library, the runtime and the FDI blocks
(fdi/registry.py's observers: ATDNN, physics, linear, GRU, trim reference)."""


def code_hash() -> str:
    """Hash of the sources of CODE_FOLDERS: a changed kernel (a plant block's or an
    observer's) or scheduler is a different simulation."""
    h = hashlib.sha256()
    for folder in CODE_FOLDERS:
        for path in sorted(glob.glob(os.path.join(REPO, folder, "**", "*.py"), recursive=True)):
            with open(path, "rb") as fh:
                h.update(fh.read())
    return h.hexdigest()


def simulate(diagram: str, cases: list[dict], duration_s: float | None = None,
             signals=(), cache_dir: str | None = None, label: str = "sweep",
             refresh: bool = False, progress: bool = True) -> Sweep:
    """Run every override dict of ``cases`` as one batched simulation (cached)."""
    from acsflow.fdi.registry import REGISTRY
    from acsflow.runtime.backends import run, runner
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram
    from acsflow.runtime.results import atomic_write
    from acsflow.runtime.scheduler import RunOptions

    cache_dir = CACHE_DIR if cache_dir is None else cache_dir
    key = json.dumps({"diagram": _diagram_hash(diagram), "code": code_hash(), "cases": cases,
                      "files": _files_hash(cases),
                      "duration": duration_s, "signals": list(signals)}, sort_keys=True)
    digest = hashlib.sha256(key.encode()).hexdigest()[:12]
    path = os.path.join(cache_dir, f"{label}_{digest}.npz")
    if not refresh and os.path.isfile(path):
        try:
            with np.load(path, allow_pickle=False) as z:
                return Sweep(z["time_s"], {s: z[s] for s in signals}, cases,
                             float(z["sample_s"]))
        except (OSError, ValueError, KeyError, EOFError):
            pass  # damaged: simulate again
    t0 = time.perf_counter()
    plan = resolve(load_diagram(diagram, REGISTRY, cases, duration_s))
    print(f"{label}: simulating {plan.batch} scenarios x {plan.n_steps} steps of "
          f"{os.path.basename(diagram)} ...", file=sys.stderr)
    note = runner(plan)[1]
    if note:  # e.g. a block kernel numba cannot compile: hours instead of seconds
        print(f"{label}: {note}", file=sys.stderr)
    res = run(plan, options=RunOptions(progress=progress))
    time_s = np.asarray(res.time)[1:]
    out = {}
    for s in signals:
        if s not in res.signals:
            raise KeyError(f"{diagram}: no logged signal {s!r}")
        v = np.asarray(res.signals[s], np.float64)[1:]  # (T, B, ...) -> (B, T, ...)
        out[s] = np.moveaxis(v, 0, 1)
    sample_s = float(time_s[1] - time_s[0])
    os.makedirs(cache_dir, exist_ok=True)
    atomic_write(path, lambda fh: np.savez(fh, time_s=time_s, sample_s=sample_s, **out))
    print(f"{label}: {time.perf_counter() - t0:.0f} s -> {path}", file=sys.stderr)
    return Sweep(time_s, out, cases, sample_s)
