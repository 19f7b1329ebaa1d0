"""Choosing the backend that runs a plan: compiled where every block allows it."""

from __future__ import annotations

import numpy as np

from acsflow.runtime.graph import Plan
from acsflow.runtime.scheduler import RunOptions, simulate

BACKENDS = ("compiled", "interpreted")


def runner(plan: Plan, backend: str = "compiled"):
    """(simulate function, note): the note names the blocks that force the interpreter."""
    if backend == "interpreted":
        return simulate, None
    from acsflow.runtime.compiled import compiled_support, simulate_compiled

    blockers = compiled_support(plan)
    if blockers:
        return simulate, "using the interpreted backend; not compilable: " + ", ".join(blockers)
    return simulate_compiled, None


def run(plan: Plan, sinks=(), options: RunOptions | None = None, backend: str = "compiled"):
    """Simulate ``plan`` with ``backend`` (falling back to the interpreter when needed)."""
    fn, _ = runner(plan, backend)
    # NaN/inf are reported by the scheduler (block, port, scenario, time) in one line;
    # numpy's own floating-point warnings would only add noise.
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return fn(plan, sinks, options or RunOptions())
