"""The residual generators the FDI studies can run: the ATDNN and its rivals, by name."""

from __future__ import annotations

import os

GRU_DIR = os.path.join("out", "models")
"""Where ``acsflow fdi train-gru`` writes the GRU rivals (AXIS_gru.npz); not committed."""
DETECTORS = ("atdnn", "linear", "baseline", "gru")


def detector(name: str, axis: str, models_dir: str):
    """The residual generator ``name`` (one of DETECTORS) for ``axis``; ValueError (one
    line) for an unknown name or a missing or damaged model file."""
    from acsflow.fdi.model import load_model
    from acsflow.fdi.rivals import LinearObserver, load_gru
    from acsflow.fdi.study import Observer

    if name == "atdnn":
        return Observer(axis, load_model(os.path.join(models_dir, f"{axis}.npz")))
    if name == "linear":
        return LinearObserver()
    if name == "baseline":
        return Observer("baseline")
    if name == "gru":
        return load_gru(os.path.join(GRU_DIR, f"{axis}_gru.npz"))
    raise ValueError(f"unknown detector {name!r} (choose from {', '.join(DETECTORS)})")
