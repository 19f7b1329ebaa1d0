"""Sizes before work: what a sweep of B scenarios will need, estimated from one of them.

A run holds its logs (T x B x each logged signal, float64), every block's outputs and
states with a few copies for the integrator's stages, the batched parameters, and, while
loading, one flattened diagram per scenario. :func:`estimate` adds these up from a plan
resolved for one scenario; :func:`refusal` turns an estimate beyond the machine's
available memory into one line naming the product (``omega0 x k: 1,000,000 scenarios``).
"""

from __future__ import annotations

import os

import numpy as np

STAGE_COPIES = 6  # [R] outputs and states held per step: the value and rk4's stages
LOAD_BYTES_PER_NODE = 4096  # [R] one leaf block's flattened parameters per scenario


def available_bytes() -> int | None:
    """Memory the machine can give now (MemAvailable), else its physical memory."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (OSError, ValueError, AttributeError):
        return None


def estimate(plan, batch: int) -> dict[str, int]:
    """Bytes by part for ``plan`` (resolved for one scenario) run with ``batch`` scenarios."""
    n_log = plan.n_steps // plan.log_every + 1
    logs = sum(n_log * int(np.prod(s.shape, dtype=np.int64)) for s in plan.logged) * 8
    per = 0
    for node in plan.nodes:
        outs = sum(int(np.prod(s, dtype=np.int64)) for s in node.output_shapes)
        nx = int(node.x0.shape[1]) if node.x0.ndim == 2 else 0
        params = sum(int(np.asarray(a).nbytes) // max(len(a), 1) for a in node.arrays.values())
        per += (outs + nx) * 8 * STAGE_COPIES + params
    load = len(plan.nodes) * LOAD_BYTES_PER_NODE
    return {"logs": logs * batch, "state": per * batch, "loading": load * batch}


def _gb(n: float) -> str:
    return f"{n / 1e9:.3g} GB" if n >= 1e8 else f"{n / 1e6:.3g} MB"


def refusal(plan, batch: int, product: str, load_s: float = 0.0,
            available: int | None = None) -> str | None:
    """One line when ``batch`` scenarios of ``plan`` need more memory than is available
    (``load_s``: CPU seconds one scenario took to load, for the time estimate), else None."""
    available = available_bytes() if available is None else available
    parts = estimate(plan, batch)
    need = sum(parts.values())
    if available is None or need <= available:
        return None
    detail = ", ".join(f"{k} {_gb(v)}" for k, v in parts.items())
    when = f"; loading alone would take about {load_s * batch / 60:.0f} min" \
        if load_s * batch > 60 else ""
    return (f"{product}: {batch:,} scenarios need about {_gb(need)} ({detail}), more than "
            f"the {_gb(available)} of memory available{when}")
