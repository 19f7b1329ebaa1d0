"""One Simulator: a diagram source, a backend and run options -> results.

Every caller that simulates a diagram file goes through here: ``acsflow run``
(acsflow/cli.py), the Python API (acsflow/api.py), the executors' chunks
(runtime/executors.py) and the FDI sweeps (fdi/scenarios/sweep.py, datasets.py).

* :class:`Source`: what to load (file, registry, one override dict per scenario,
  duration, imports allowed, extra logged signals); ``source.plan()`` is the one place
  that loads and resolves.
* :class:`Simulator`: ``run(sinks)`` one batched run in this process (``auto`` picks the
  engine, runtime/backends.py), ``batch(executor, chunk)`` the same scenarios cut into
  chunks on an executor (runtime/executors.py), ``stream(sink)`` a run into a sink,
  ``manifest(...)`` what produced the results (runtime/manifest.py).
* :func:`executing`: the executor that sweeps run on while the block is active (what
  ``acsflow fdi campaign --executor dask`` sets for the studies it calls), read by
  :func:`current_executor`; none: in this process.
* :class:`RunHooks`: what a registry adds around a run (load-time checks, a sink that
  knows its signals, meta after the run); the core adds none. The CLI takes them from
  the registry module it loads blocks from (acsflow/registry.py ``HOOKS``).

Floating-point warnings are silenced during a run: NaN/inf are reported by the driver
(block, port, scenario, time) in one line.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acsflow.runtime.driver import RunOptions
from acsflow.runtime.graph import Plan
from acsflow.runtime.results import Results

BUILTIN_REGISTRY = "acsflow.blocks.registry:REGISTRY"


@dataclass(frozen=True)
class RunHooks:
    """What a block registry adds around a run (all optional).

    ``check(diagram) -> [(Where, message)]``: problems of a loaded FlatDiagram beyond the
    core's; ``sink(plan, path=, url=, scenarios=) -> sink | None``: a recording sink for a
    plan it recognises (else the plain RerunSink); ``after(results)``: adds to
    ``results.meta`` after a finished run."""

    check: Callable[[Any], list] | None = None
    sink: Callable[..., Any] | None = None
    after: Callable[[Results], None] | None = None


NO_HOOKS = RunHooks()


def registry_named(spec: str) -> dict:
    """The registry named ``module:attribute`` (what executor workers import)."""
    import importlib

    module, _, name = spec.partition(":")
    return getattr(importlib.import_module(module), name)


@dataclass(frozen=True)
class Batch:
    """A sweep: ``diagram`` file, ``scenarios`` (one override dict each), run settings."""

    diagram: str
    scenarios: tuple = ({},)
    duration: float | None = None
    backend: str = "compiled"
    on_nonfinite: str = "stop"
    registry: str = BUILTIN_REGISTRY
    """``module:name`` of the block registry, imported by each worker (the CLI passes the
    one with the FDI blocks; runtime itself never imports acsflow.fdi)."""

    def __post_init__(self):
        object.__setattr__(self, "diagram", os.path.abspath(self.diagram))
        object.__setattr__(self, "scenarios", tuple(dict(s) for s in self.scenarios))


@dataclass(frozen=True)
class Source:
    """A diagram file and what its run overrides: one dict per scenario (``--set`` keys).

    ``registry``: a dict of block types, or ``module:attribute`` naming one (needed to
    run on other processes)."""

    diagram: str
    registry: Any = BUILTIN_REGISTRY
    scenarios: tuple = ({},)
    duration: float | None = None
    allow_imports: bool = False
    log: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "scenarios", tuple(dict(s) for s in self.scenarios) or ({},))
        object.__setattr__(self, "log", tuple(self.log))

    def blocks(self) -> dict:
        return registry_named(self.registry) if isinstance(self.registry, str) \
            else self.registry

    def flat(self, scenarios=None):
        """The flattened diagram (runtime/loader.py) of ``scenarios`` (default all); a
        batch through the diagram's kept template (runtime/template.py ``kept``)."""
        from acsflow.runtime.loader import load_diagram
        from acsflow.runtime.template import kept

        scenarios = list(self.scenarios if scenarios is None else scenarios)
        template = kept(self.diagram, self.blocks(), self.duration, self.allow_imports,
                        self.log) if len(scenarios) > 1 else None
        return load_diagram(self.diagram, self.blocks(), scenarios, self.duration,
                            self.allow_imports, self.log, template)

    def plan(self, scenarios=None) -> Plan:
        """Loaded and resolved (raises DiagramError listing every problem)."""
        from acsflow.runtime.graph import resolve

        return resolve(self.flat(scenarios))


@dataclass
class Simulator:
    """Runs a :class:`Source` with ``backend`` (auto, compiled, interpreted) and
    ``options`` (runtime/driver.py RunOptions); ``plan``: already resolved (else loaded on
    first use)."""

    source: Source
    backend: str = "compiled"
    options: RunOptions = field(default_factory=RunOptions)
    plan: Plan | None = None
    note: str | None = None  # why the engine chosen is not the one asked for (after run)

    def __post_init__(self):
        if self.plan is None:
            self.plan = self.source.plan()

    def runner(self):
        """(simulate function, note) for this plan and backend (runtime/backends.py)."""
        from acsflow.runtime.backends import runner

        return runner(self.plan, self.backend, self.options.progress,
                      getattr(self.options, "resume", None))

    def run(self, sinks=(), fn=None) -> Results:
        """One batched run of every scenario in this process (``fn``: a runner's function
        already chosen)."""
        if fn is None:
            fn, self.note = self.runner()
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return fn(self.plan, list(sinks), self.options)

    def stream(self, sink) -> Results:
        """A run whose rows go to ``sink`` as they are final (``write``/``close``)."""
        return self.run([sink])

    def batch(self, executor, chunk: int | None = None) -> Results:
        """The scenarios cut into chunks of ``chunk`` on ``executor`` (runtime/executors.py),
        put back together in their order: bit for bit the same as :meth:`run`. ``auto``
        runs each chunk compiled (no tiers per chunk)."""
        s = self.source
        if not isinstance(s.registry, str):
            raise ValueError("running on an executor needs a registry named "
                             "'module:attribute' (workers import it)")
        backend = "compiled" if self.backend == "auto" else self.backend
        job = Batch(s.diagram, s.scenarios, s.duration, backend, self.options.on_nonfinite,
                    registry=s.registry)
        return executor.run([job], chunk=chunk)[0]

    def manifest(self, argv=(), sets=(), batch=(), duration=None, blocks=None) -> dict:
        """What produced this run's results (runtime/manifest.py)."""
        from acsflow.runtime.manifest import build_manifest

        return build_manifest(self.plan, argv=list(argv), sets=list(sets), batch=list(batch),
                              duration=duration, backend=self.backend,
                              on_nonfinite=self.options.on_nonfinite, blocks=blocks,
                              allow_imports=self.source.allow_imports)


_EXECUTORS: list = []  # the stack of executors given by `executing`


@contextmanager
def executing(executor):
    """Sweeps that ask :func:`current_executor` run on ``executor`` inside the block
    (whichever thread they run in); ``None``: in this process."""
    _EXECUTORS.append(executor)
    try:
        yield executor
    finally:
        _EXECUTORS.pop()


def current_executor():
    """The executor of the innermost :func:`executing` block, or None."""
    return _EXECUTORS[-1] if _EXECUTORS else None
