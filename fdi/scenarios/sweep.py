"""Batched simulation of many scenarios of one diagram, cached on disk by what defines them.

The FDI studies (thresholds, tables, robustness, campaigns) simulate hundreds of scenarios
of diagrams/setpoint.yaml or acs.yaml. :func:`simulate` runs them as one batched run
(runtime/simulator.py: the auto backend, a progress bar; or on an executor) and keeps
only the logged signals the study needs, as (B, T[, 3]) float arrays without the t = 0
sample (fdi/signals.py). The run cache (runtime/runcache.py) is keyed by every file the
loader read, the build key, the parameter values and the signal list, so editing a
diagram, a file it names or a kernel simulates again; ``refresh`` forces it.
"""

from __future__ import annotations

import glob
import hashlib
import os
import sys
import time
from dataclasses import replace

from acsflow.fdi.signals import Sweep
from acsflow.runtime.manifest import REPO
from acsflow.runtime.runcache import data_dir

CACHE_DIR = data_dir()
"""Where simulated data (sweeps, training sets) are cached: $ACSFLOW_DATA, else the user's
cache folder (runtime/runcache.py data_dir)."""
REGISTRY_NAME = "acsflow.fdi.registry:REGISTRY"
"""The blocks the studies' diagrams name (by name: executor workers import it)."""

CODE_FOLDERS = ("blocks", "runtime", os.path.join("fdi", "observers"))
"""Where the simulated code lives: the block library, the runtime and the FDI blocks
(fdi/registry.py's observers: ATDNN, physics, linear, GRU, trim reference)."""


def code_hash() -> str:
    """Hash of the sources of CODE_FOLDERS: a changed kernel (a plant block's or an
    observer's) or scheduler is a different simulation (the envelope campaign's batch
    reductions are keyed by it)."""
    h = hashlib.sha256()
    for folder in CODE_FOLDERS:
        for path in sorted(glob.glob(os.path.join(REPO, folder, "**", "*.py"), recursive=True)):
            with open(path, "rb") as fh:
                h.update(fh.read())
    return h.hexdigest()


def simulate(diagram: str, cases: list[dict], duration_s: float | None = None,
             signals=(), cache_dir: str | None = None, label: str = "sweep",
             refresh: bool = False, progress: bool = True, executor=None) -> Sweep:
    """Run every override dict of ``cases`` as one batched simulation (cached); with
    ``executor`` (runtime/executors.py; default the one of runtime/simulator.py
    ``executing``, else none), in chunks on it: the same results bit for bit."""
    from acsflow.runtime.runcache import RunCache
    from acsflow.runtime.scheduler import RunOptions
    from acsflow.runtime.simulator import Simulator, Source, current_executor

    executor = executor if executor is not None else current_executor()
    t0 = time.perf_counter()
    sim = Simulator(Source(diagram, REGISTRY_NAME, cases, duration_s), "auto",
                    RunOptions(progress=progress))

    def execute(sim):
        plan = sim.plan
        print(f"{label}: simulating {plan.batch} scenarios x {plan.n_steps} steps of "
              f"{os.path.basename(diagram)} ...", file=sys.stderr)
        if executor is not None:
            return sim.batch(executor)
        fn, note = sim.runner()
        if note:  # e.g. a block kernel numba cannot compile: hours instead of seconds
            print(f"{label}: {note}", file=sys.stderr)
        return sim.run(fn=fn)

    cache = RunCache(CACHE_DIR if cache_dir is None else cache_dir)
    res, path, hit = cache.run(sim, signals, label, refresh, execute)
    if not hit:
        print(f"{label}: {time.perf_counter() - t0:.0f} s -> {path}", file=sys.stderr)
    return replace(Sweep.of_results(res), cases=list(cases))
