"""Choosing the backend that runs a plan: compiled where every block allows it.

``auto`` picks by expected work (one line says why): the cached numba build when there is
one; for a small batch the generated loop in Python, alone for a short run (about 35 us
per block and step and scenario, measured) or while the numba build compiles in the
background ("tiered"), unless Python would do only a sliver of a long run before the build
is ready (then the compile runs here: stepping in Python beside it only slows it on 2
cores); for a larger batch the interpreter (vectorised over the batch) when
it would finish before a compile would (about 0.8 s of compile per block), else the
compile.
"""

from __future__ import annotations

import os
import sys

from acsflow.runtime.graph import Plan
from acsflow.runtime.scheduler import simulate

BACKENDS = ("auto", "compiled", "interpreted")
PYTHON_S_PER_BLOCK_STEP = 35e-6
"""Measured: the single-axis diagram (19 blocks) runs 660 us/step in Python at B = 1."""
INTERPRETED_S_PER_BLOCK_STEP = 70e-6
"""Measured: the interpreter runs it at 1.3 ms/step (B = 1; weakly growing with B)."""
COMPILE_S_PER_BLOCK = 0.8
"""Measured: a cold numba build of the single-axis diagram takes about 15 s of CPU."""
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
    """(``compiled`` | ``tiered`` | ``python`` | ``interpreted``, the reason in a few words)."""
    from acsflow.runtime import build

    blockers = build.declared_problems(plan)
    if blockers:
        return "interpreted", "not compilable: " + ", ".join(blockers)
    if build.cached(plan):
        return "compiled", "cached build"
    blocks, steps = len(plan.nodes), plan.n_steps + 1
    compile_s = COMPILE_S_PER_BLOCK * blocks
    if plan.batch <= SMALL_BATCH:
        python_s = PYTHON_S_PER_BLOCK_STEP * blocks * steps * plan.batch
        if python_s < SHORT_S:
            return "python", f"no cached build, ~{python_s:.1f} s in Python: no compile"
        if os.environ.get("ACSFLOW_BACKGROUND_BUILD") == "0":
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


def runner(plan: Plan, backend: str = "compiled", progress: bool = False):
    """(simulate function, note): the note names the blocks that force the interpreter.
    With ``progress``, ``auto`` says what it picked and why in one line on stderr."""
    if backend == "interpreted":
        return simulate, None
    from acsflow.runtime.compiled import compiled_support, simulate_compiled

    note = None
    if backend == "auto":
        backend, why = choose(plan)
        if progress:
            print(f"acsflow: backend auto: {backend} ({why})", file=sys.stderr)
        if backend == "interpreted":
            quiet_note = not progress and why.startswith("not compilable")
            return simulate, f"using the interpreted backend; {why}" if quiet_note else None
        if backend in ("python", "tiered"):
            def tiered(plan, sinks=(), options=None, tier=backend):
                return simulate_compiled(plan, sinks, options, tier=tier)
            return tiered, note
    blockers = compiled_support(plan, progress=progress)
    if blockers:
        return simulate, "using the interpreted backend; not compilable: " + ", ".join(blockers)
    return simulate_compiled, note
