"""The block registry with the FDI blocks added (the CLI loads diagrams with this one), and
what FDI adds around a run (``HOOKS``, runtime/simulator.py RunHooks): the detector slots'
file checks, the FDI recording, the declarations kept in the results."""

from __future__ import annotations

from acsflow.blocks.registry import FAMILIES, build_registry
from acsflow.fdi.observers import gru_model, identification, linear, observer, physics, reference
from acsflow.runtime.simulator import RunHooks

REGISTRY = build_registry(*FAMILIES, observer, reference, linear, gru_model, physics,
                          identification)


def _check(diagram) -> list:
    """Mismatched files in the detector slots (fdi/observers/identity.py)."""
    from acsflow.fdi.observers.identity import slot_problems

    return slot_problems(diagram)


def _sink(plan, **given):
    """The FDI recording (fdi/reports/recording.py) for a run with detectors, else None."""
    from acsflow.fdi.reports.recording import fdi_sink, is_fdi_run

    return fdi_sink(plan, **given) if is_fdi_run(s.key for s in plan.logged) else None


def _after(results) -> None:
    """A run with detectors (diagrams/fdi/acs.yaml) keeps what they declared, per scenario,
    in ``meta['fdi_declarations']`` (``acsflow fdi declared`` reads them too)."""
    from acsflow.fdi.reports.recording import is_fdi_run

    if is_fdi_run(results.signals) and len(results.time) > 2:
        from acsflow.fdi.decision.views import run_declarations

        results.meta["fdi_declarations"] = run_declarations(results)


HOOKS = RunHooks(check=_check, sink=_sink, after=_after)
