"""Choosing the backend that runs a plan: compiled where every block allows it.

``auto`` picks by expected work (one line says why): the cached numba build when there is
one; for a small batch the generated loop in Python, alone for a short run (about 12 us
per block and step and scenario, measured) or while the numba build compiles in the
background ("tiered"), unless Python would do only a sliver of a long run before the build
is ready (then the compile runs here: stepping in Python beside it only slows it on 2
cores); for a larger batch the interpreter (vectorised over the batch) when
it would finish before a compile would (about 0.8 s of compile per block), else the
compile. Where that compile must come first, the composed build (runtime/compose_build.py:
per subsystem structure, its compile estimated from the generated functions not built
before) runs instead when its
compile and slower steps cost this run less, while the fused loop compiles in the background
for the next run (with background builds off, as under pytest, nothing outlives the run).
"""

from __future__ import annotations

import os
import sys

import numpy as np

from acsflow.runtime.graph import Plan
from acsflow.runtime.scheduler import simulate

BACKENDS = ("auto", "compiled", "composed", "interpreted")
PYTHON_S_PER_BLOCK_STEP = 12e-6
"""Measured (session 10, one thread, CPU, per block and step at B = 1): axis.yaml 8.8 us,
patterns/F1.yaml 10.6 us, acs.yaml 17.0 us; **[R]** 12 us between them."""
INTERPRETED_S_PER_BLOCK_STEP = 70e-6
"""Measured: the interpreter runs it at 1.3 ms/step (B = 1; weakly growing with B)."""
COMPILE_S_PER_BLOCK = 0.8
"""Measured: a cold numba build of the single-axis diagram takes about 15 s of CPU."""
GLUE_S = 2.0
"""The composed glue of a plan whose structures are all built: about 1-2 s of CPU (7.5 s
for F1's 11 instances at load 23, session 9)."""
COMPOSED_EXTRA_S_PER_BLOCK_STEP = 6e-9
"""**[R]** What a step of the composed build costs beyond the fused loop's, per block and
scenario; measured (session 11, one thread, benchmarks/step_cost.py): F1 1230-1280
against 880-930 ns/step (86 blocks: +4 ns per block), axis.yaml 233 against 122 (23
blocks: +5), benchmarks/single_axis.yaml 138 against 72 (10 blocks: +7)."""
SHORT_S = 3.0
"""A Python run expected under this many seconds starts no compile."""
SMALL_BATCH = 4
TIERED_MAX = 10.0
"""Tiered only while the Python run is under this many times the compile. Measured on
patterns/F1.yaml (80 blocks, 18M steps, load 10 on 2 cores, cold): tiered 546 s wall /
308 s CPU (Python stepped 0.6 % of the run meanwhile), compiled here 256 s / 193 s."""
# ACSFLOW_BACKGROUND_BUILD=0 (the test suite): compile here instead of "tiered", so that no
# build outlives its run.


def choose(plan: Plan) -> tuple[str, str]:
    """(``compiled`` | ``composed`` | ``tiered`` | ``python`` | ``interpreted``, the reason in
    a few words). Where a compile must come first and background builds are on, the
    composed build (per subsystem structure, cheaper to compile, slower per step) runs
    while the fused loop compiles in the background for the next run, unless the run is
    long enough that its slower steps would cost more than the compile it saves."""
    backend, why = _choose(plan)
    if backend != "compiled" or build_cached(plan):
        return backend, why
    from acsflow.runtime.compose_build import plan_build

    try:
        compose_s = GLUE_S + plan_build(plan).unbuilt_seconds()
    except Exception:  # noqa: BLE001 - a plan the composed build cannot cut: the fused loop
        return backend, why
    fused_s = COMPILE_S_PER_BLOCK * len(plan.nodes)
    extra_s = COMPOSED_EXTRA_S_PER_BLOCK_STEP * len(plan.nodes) * (plan.n_steps + 1) * plan.batch
    if compose_s + extra_s >= fused_s:  # a run long enough to pay for the fused compile
        return backend, why
    if not background_builds():  # no build may outlive the run: the cheaper one for this run
        return "composed", (f"no cached build, background builds off: composing per subsystem "
                            f"(~{compose_s:.0f} s CPU) costs this run less than the fused "
                            f"loop's compile (~{fused_s:.0f} s CPU)")
    return "composed", (f"no cached build: composing per subsystem (~{compose_s:.0f} s CPU) "
                        f"while the fused loop compiles in the background (~{fused_s:.0f} s "
                        "CPU) for the next run")


def build_cached(plan: Plan) -> bool:
    from acsflow.runtime import build

    return build.cached(plan)


def background_builds() -> bool:
    return os.environ.get("ACSFLOW_BACKGROUND_BUILD") != "0"


def _choose(plan: Plan) -> tuple[str, str]:
    from acsflow.runtime import build

    blockers = build.declared_problems(plan)
    if blockers:
        return "interpreted", "not compilable: " + ", ".join(blockers)
    if build_cached(plan):
        return "compiled", "cached build"
    blocks, steps = len(plan.nodes), plan.n_steps + 1
    compile_s = COMPILE_S_PER_BLOCK * blocks
    if plan.batch <= SMALL_BATCH:
        python_s = PYTHON_S_PER_BLOCK_STEP * blocks * steps * plan.batch
        if python_s < SHORT_S:
            return "python", f"no cached build, ~{python_s:.1f} s in Python: no compile"
        if not background_builds():
            return "compiled", "no cached build, background builds off: compiling"
        if python_s > TIERED_MAX * compile_s:
            return "compiled", (f"no cached build, ~{python_s:.0f} s in Python against "
                                f"~{compile_s:.0f} s CPU of compile: compiling first")
        return "tiered", (f"no cached build, ~{python_s:.0f} s in Python: stepping in Python "
                          f"while the fused loop compiles (~{compile_s:.0f} s CPU)")
    interpreted_s = INTERPRETED_S_PER_BLOCK_STEP * blocks * steps
    if interpreted_s < compile_s:
        return "interpreted", (f"no cached build, batch {plan.batch}: ~{interpreted_s:.0f} s "
                               f"interpreted < ~{compile_s:.0f} s compile")
    return "compiled", f"no cached build, batch {plan.batch}: compiling (~{compile_s:.0f} s CPU)"


def runner(plan: Plan, backend: str = "compiled", progress: bool = False,
           resume: str | None = None):
    """(simulate function, note): the note names the blocks that force the interpreter.
    With ``progress``, ``auto`` says what it picked and why in one line on stderr; resuming
    (``resume``: a checkpoint file) it takes the backend that made the checkpoint."""
    if backend == "auto" and resume and _checkpoint_backend(resume) in BACKENDS[1:]:
        backend = _checkpoint_backend(resume)
    if backend == "interpreted":
        return simulate, None
    if backend == "composed":
        return _composed_runner(plan, progress, fused_after=False)
    from acsflow.runtime.compiled import compiled_support, simulate_compiled

    note = None
    if backend == "auto":
        backend, why = choose(plan)
        if progress:
            print(f"acsflow: backend auto: {backend} ({why})", file=sys.stderr)
        if backend == "interpreted":
            quiet_note = not progress and why.startswith("not compilable")
            return simulate, f"using the interpreted backend; {why}" if quiet_note else None
        if backend == "composed":
            return _composed_runner(plan, progress, fused_after=background_builds())
        if backend in ("python", "tiered"):
            def tiered(plan, sinks=(), options=None, tier=backend):
                return simulate_compiled(plan, sinks, options, tier=tier)
            return tiered, note
    blockers = compiled_support(plan, progress=progress)
    if blockers:
        return simulate, "using the interpreted backend; not compilable: " + ", ".join(blockers)
    return simulate_compiled, note


def _composed_runner(plan: Plan, progress: bool, fused_after: bool):
    """(simulate function, note) for the composed build: compiled (or loaded) here first;
    where numba cannot compile it, the compiled backend's check names the blocks and the
    interpreter runs (as for the fused loop)."""
    from acsflow.runtime import build
    from acsflow.runtime.compose_build import plan_build
    from acsflow.runtime.compose_engine import probe_args, simulate_composed

    blockers = build.declared_problems(plan)
    if not blockers:
        try:
            plan_build(plan).compiled_entry(probe_args(plan), progress)
        except Exception:  # noqa: BLE001 - any numba failure: the fused loop's check says why
            return runner(plan, "compiled", progress)

        def composed(plan, sinks=(), options=None):
            return simulate_composed(plan, sinks, options, fused_after)
        return composed, None
    return simulate, "using the interpreted backend; not compilable: " + ", ".join(blockers)


def _checkpoint_backend(path: str) -> str | None:
    """The backend that wrote checkpoint ``path`` (None if unreadable: the run says why)."""
    import json

    try:
        with np.load(path, allow_pickle=False) as data:
            return json.loads(str(data["_info"])).get("backend")
    except Exception:  # noqa: BLE001 - the checkpoint's own load reports what is wrong
        return None

