"""The manifest of a run: what produced a result file, enough to re-run it bit for bit.

``build_manifest`` gathers the sha256 of every diagram file the loader read (subsystems
too), the resolved parameters of each leaf block per scenario, the seeds, the overrides
given (``--set``, ``--batch`` and a ``--grid`` as the lists it expands to, ``--blocks``),
the run options (duration, backend), the versions of the numerical packages (read from
their metadata, nothing is imported), the Python version, the git revision of the acsflow
checkout (and whether it is dirty) and the command line.
The CLI stores it in ``Results.meta['manifest']``; ``acsflow rerun`` reads it back and
refuses when any hashed file (diagrams, data files, imported modules) has changed.
"""

from __future__ import annotations

import hashlib
import os
import platform
import subprocess
import sys
from importlib import metadata
from typing import Any

from acsflow.runtime.graph import Plan

MANIFEST_VERSION = 1
PACKAGES = ("numpy", "scipy", "control", "networkx", "numba", "rerun-sdk", "torch", "pyyaml",
            "acsflow")
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def file_sha256(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 16), b""):
            h.update(block)
    return h.hexdigest()


def diagram_hashes(files) -> dict[str, Any]:
    """Per-file sha256 and one sha256 over all of them (order of reading, top file first)."""
    per = {}
    for f in files:
        try:
            per[f] = file_sha256(f)
        except OSError:
            per[f] = None
    combined = hashlib.sha256()
    for f, digest in per.items():
        combined.update(f"{os.path.basename(f)}\0{digest}\n".encode())
    return {"files": per, "sha256": combined.hexdigest()}


def package_versions(names=PACKAGES) -> dict[str, str | None]:
    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def git_revision(folder: str = REPO) -> dict[str, Any] | None:
    """``{"revision": sha, "dirty": bool}`` of the checkout holding acsflow, None outside one."""
    def git(*args):
        return subprocess.run(["git", "-C", folder, *args], capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip()

    try:
        revision = git("rev-parse", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        return None
    return {"revision": revision, "dirty": dirty}


def _plain(value):
    """JSON-ready values (numpy scalars and arrays to numbers and lists)."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def build_manifest(plan: Plan, *, argv: list[str], sets: list[str] | None = None,
                   batch: list[str] | None = None, duration: float | None = None,
                   backend: str | None = None, on_nonfinite: str | None = None,
                   blocks: list[str] | None = None, allow_imports: bool = False) -> dict:
    d = plan.diagram
    files = list(getattr(d, "files", ()) or (d.file,))
    files += [os.path.abspath(b) for b in blocks or () if b.endswith(".py")
              and os.path.abspath(b) not in files]  # --blocks files are code it re-runs
    return {
        "version": MANIFEST_VERSION,
        "diagram": {"name": d.name, "file": d.file, "path": os.path.abspath(d.file),
                    **diagram_hashes(files)},
        "parameters": {path: [_plain(values) for values in node.params]
                       for path, node in d.nodes.items()},
        "seeds": list(d.simulation.seeds),
        "overrides": {"set": list(sets or []), "batch": list(batch or []),
                      **({"blocks": [os.path.abspath(b) if b.endswith(".py") else b
                                     for b in blocks]} if blocks else {}),
                      **({"allow_imports": True} if allow_imports else {})},
        "run": {"duration": duration, "backend": backend, "on_nonfinite": on_nonfinite,
                "dt": plan.dt, "n_steps": plan.n_steps, "integrator": d.simulation.integrator},
        "packages": package_versions(),
        "python": {"version": platform.python_version(), "implementation":
                   platform.python_implementation(), "executable": sys.executable},
        "git": git_revision(),
        "command": ["acsflow", *argv],
        "cwd": os.getcwd(),
    }


def changed_file(manifest: dict) -> str | None:
    """Why the files a manifest's run read cannot be re-read as they were (one line), or
    None: the diagram it names must be one of the hashed files, and every hashed file
    (diagrams, data files, imported modules) must still have its sha256."""
    diagram = manifest.get("diagram") or {}
    path = diagram.get("path") or diagram.get("file")
    then = diagram.get("files")
    if not isinstance(path, str):
        return "the manifest names no diagram file"
    if not isinstance(then, dict) or not then:
        return "the manifest holds no file hashes to check the re-read files against"
    if not any(os.path.realpath(path) == os.path.realpath(str(f)) for f in then):
        return (f"the manifest's diagram {path} is not among the files it hashed "
                "(the result file was edited?)")
    now = diagram_hashes(then)["files"]
    for f, digest in then.items():
        if now.get(f) != digest:
            state = "is gone" if now.get(f) is None else "has changed"
            return f"{f} {state} since the run (sha256 differs from the manifest's)"
    return None


def run_argv(manifest: dict, out: str) -> tuple[list[str], str | None]:
    """The ``acsflow run`` arguments that repeat a manifest's run into ``out``; ValueError
    (one line) when a file it read has changed since (:func:`changed_file`), so nothing
    the result file points at runs unchecked. The second item is kept for notes (None)."""
    problem = changed_file(manifest)
    if problem:
        raise ValueError(f"refusing to re-run: {problem}")
    diagram = manifest.get("diagram") or {}
    path = diagram.get("path") or diagram.get("file")
    argv = ["run", path, "--quiet", "--out", out]
    over = manifest.get("overrides") or {}
    for item in over.get("set") or []:
        argv += ["--set", str(item)]
    for item in over.get("batch") or []:
        argv += ["--batch", str(item)]
    for item in over.get("blocks") or []:
        argv += ["--blocks", str(item)]
    if over.get("allow_imports"):
        argv += ["--allow-imports"]  # the modules it names are hashed above
    run = manifest.get("run") or {}
    if run.get("duration") is not None:
        argv += ["--duration", repr(float(run["duration"]))]
    if run.get("backend"):
        argv += ["--backend", str(run["backend"])]
    if run.get("on_nonfinite"):
        argv += ["--on-nonfinite", str(run["on_nonfinite"])]
    return argv, None


def compare_results(old, new) -> str | None:
    """None when ``new`` is bit-identical to ``old`` (time and every signal), else one line."""
    if old.time.shape != new.time.shape or old.time.tobytes() != new.time.tobytes():
        return f"time axis differs ({len(old.time)} vs {len(new.time)} samples)"
    if set(old.signals) != set(new.signals):
        gone = sorted(set(old.signals) ^ set(new.signals))
        return f"the logged signals differ: {', '.join(gone[:5])}"
    bad = [k for k in sorted(old.signals)
           if old[k].dtype != new[k].dtype or old[k].shape != new[k].shape
           or old[k].tobytes() != new[k].tobytes()]
    if not bad:
        return None
    first = bad[0]
    detail = ""
    if old[first].shape == new[first].shape:
        import numpy as np

        with np.errstate(invalid="ignore"):
            delta = np.nanmax(np.abs(old[first].astype(float) - new[first].astype(float)),
                              initial=0.0)
        detail = f", max |difference| {delta:.3g}"
    return f"{len(bad)} of {len(old.signals)} signals differ (first: {first}{detail})"
