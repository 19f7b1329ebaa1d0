"""The Python API: load a diagram, set/batch/grid parameters, simulate, get a Result.

    import acsflow.api as af
    d = af.load("diagrams/axis.yaml").set(log_s=1.0).grid(setpoint_deg=[2.5, 5])
    r = d.simulate(duration=60)          # acsflow.runtime.labelled.Result
    r["body.angle"], r.units, r.manifest, r.to_xarray(), r.plot("body.angle", out="a.png")
    r = af.replay("diagrams/fdi/detectors/linear.yaml", {"clipped": u, "torque": tau, ...})

A thin layer over the runtime the CLI uses (loader, graph, backends, manifest) with the
same override keys as ``--set`` (``name``, ``sub.name``, ``path/block.param``,
``simulation.dt``, ``seed``) and the same sweeps (acsflow/sweeps.py).

Linear analysis and step metrics::

    r.step_info("body.angle", final=0.0873)   # overshoot, rise and settling time
    sys = af.load("diagrams/axis.yaml").linearize(["error.a"], ["body.angle"])  # StateSpace
"""

from __future__ import annotations

import json
import os
import sys
from dataclasses import dataclass, field, replace
from typing import Any

from acsflow.runtime.labelled import Result

__all__ = ["Diagram", "Result", "load", "open_result", "replay"]


def _merged(old: dict, new: dict | None, kw: dict) -> dict:
    return {**old, **(new or {}), **kw}


@dataclass(frozen=True)
class Diagram:
    """A diagram file with overrides; every method returns a new Diagram."""

    path: str
    blocks: tuple[str, ...] = ()  # block modules of one's own (.py files or module names)
    sets: dict[str, Any] = field(default_factory=dict)
    batches: dict[str, list] = field(default_factory=dict)
    grids: dict[str, list] = field(default_factory=dict)

    def set(self, values: dict | None = None, **kw) -> Diagram:
        """Override parameters in every scenario (``--set``)."""
        return replace(self, sets=_merged(self.sets, values, kw))

    def batch(self, values: dict | None = None, **kw) -> Diagram:
        """One scenario per list element, the lists zipped (``--batch``)."""
        return replace(self, batches=_merged(self.batches, values, kw))

    def grid(self, values: dict | None = None, **kw) -> Diagram:
        """Every combination of the lists (``--grid``), times the batch."""
        return replace(self, grids=_merged(self.grids, values, kw))

    def scenarios(self) -> list[dict]:
        from acsflow.sweeps import scenarios

        return scenarios(self.sets, {k: list(v) for k, v in self.batches.items()},
                         {k: list(v) for k, v in self.grids.items()})

    def source(self, duration: float | None = None):
        """What to load: runtime/simulator.py Source."""
        from acsflow.registry import with_blocks
        from acsflow.runtime.simulator import Source

        return Source(self.path, with_blocks(self.blocks), tuple(self.scenarios()), duration)

    def plan(self, duration: float | None = None):
        """The checked, resolved diagram (raises DiagramError listing every problem)."""
        return self.source(duration).plan()

    def simulate(self, duration: float | None = None, backend: str = "auto",
                 progress: bool | None = None, rerun: str | None = None) -> Result:
        """Run all scenarios as one batch; the Result carries the manifest and labels;
        ``rerun``: also write a recording (FILE.rrd, with its blueprint). As ``acsflow
        run``: ``backend`` auto (says what it picked and why when ``progress``), progress
        bars when ``progress`` (default: when stderr is a terminal)."""
        from acsflow.runtime.scheduler import RunOptions
        from acsflow.runtime.simulator import Simulator
        from acsflow.sweeps import as_batch_entries, labels

        if progress is None:
            progress = sys.stderr.isatty()
        sim = Simulator(self.source(duration), backend, RunOptions(progress=progress))
        swept = [*self.batches, *self.grids]
        scenarios = self.scenarios()
        if rerun is None:
            results = Result.of(sim.run())
        else:
            from acsflow.runtime.streaming import RerunSink

            results = Result.of(sim.stream(RerunSink.for_plan(
                sim.plan, path=rerun, scenarios=labels(scenarios, swept))))
        results.meta["scenarios"] = labels(scenarios, swept)
        results.meta["manifest"] = sim.manifest(
            sets=[f"{k}={json.dumps(v)}" for k, v in self.sets.items()],
            batch=as_batch_entries(scenarios, swept), duration=duration,
            blocks=list(self.blocks))
        return results

    def linearize(self, inputs: list[str], outputs: list[str], at_s: float = 0.0):
        """The continuous dynamics at the state the run reaches at ``at_s`` s as a
        python-control StateSpace (``acsflow linearize``; runtime/linearize.py); signal
        names with ':' for '.' (``error:a``). One scenario (no batch or grid)."""
        from acsflow.runtime.linearize import linearize

        return linearize(self.plan(max(at_s, 0.0) + 1.0), list(inputs), list(outputs), at_s)


def load(path: str, blocks=()) -> Diagram:
    """A diagram file; ``blocks``: modules of one's own (as ``--blocks``)."""
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: no such diagram file")
    return Diagram(path, tuple(blocks))


def open_result(path: str) -> Result:
    """A result file written by ``acsflow run --out`` or ``Result.save``."""
    return Result.load(path)


def replay(diagram, inputs: dict, period: float | None = None, dt: float | None = None,
           sets: dict | None = None, batch: dict | None = None, log=(),
           backend: str = "compiled", progress: bool = False) -> Result:
    """A subsystem diagram file (a path, or a :class:`Diagram` whose ``set`` values and
    block modules apply) run on recorded signals: ``inputs[port]`` (T, B) or (T, B, n)
    samples every ``period`` s, one FromRecords per inport, at the file's own step
    (runtime/replay.py has the details). ``sets``/``batch``: the subsystem's parameters,
    for all / per scenario; ``log``: signals inside it. Keys: its outports' names."""
    from acsflow.registry import with_blocks
    from acsflow.runtime.replay import replay as run_replay

    base = diagram if isinstance(diagram, Diagram) else load(str(diagram))
    if base.batches or base.grids:
        raise ValueError("replay: the scenarios are the records' columns: give batch=, "
                         "not Diagram.batch/grid")
    return Result.of(run_replay(base.path, inputs, with_blocks(base.blocks), period, dt,
                                {**base.sets, **(sets or {})}, batch, log, backend, progress))
