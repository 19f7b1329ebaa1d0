"""Three detectors on the coupled three-axis ACS: isolation (4.1.3) and case studies (4.2).

One detector per wheel (the thesis built yaw only; its future work asks for all three),
inside the diagrams (diagrams/fdi/acs.yaml in isolation.yaml, patterns/F1.yaml, F2.yaml),
each with the threshold curves of its own axis: the committed models/AXIS_thresholds.npz
of the pattern files, or, for another detector or the isolation study, the recall curves
of its axis's one-axis design runs (fdi/studies/one_axis.py). A run logs 3-vectors [roll,
pitch, yaw];
every axis decides on its own, so a flag names the faulty wheel (isolation). The
decisions are read from the logged signals (fdi/decision/views.py).

Case studies (thesis 4.2): case 1 puts the pattern's faults on the yaw wheel only, case 2
on roll and pitch (yaw healthy), case 3 on all three wheels.
"""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np

from acsflow.fdi.decision import views
from acsflow.fdi.decision.views import AxisView
from acsflow.fdi.observers.detectors import Detector, three_axis_keys
from acsflow.fdi.plant import AXES
from acsflow.fdi.scenarios import parameters
from acsflow.fdi.scenarios.files import ScenarioFile
from acsflow.fdi.scenarios.sweep import simulate
from acsflow.fdi.signals import Sweep
from acsflow.fdi.studies import attitude, events, one_axis
from acsflow.fdi.vocabulary import Conditions, Fault, Scenario
from acsflow.runtime.manifest import REPO

ACS_SIGNALS = ("acs.angle", "acs.setpoint", "acs.command_avg", "acs.torque_avg",
               "acs.wheel_speed", "acs.wheel_current", "acs.v_bus", "acs.i_max",
               "acs.clipped_avg")
FDI_SIGNALS = ("fdi.residual", *views.signals("fdi."))
"""What the detectors of diagrams/fdi/acs.yaml log in a three-axis run."""
CASES = {1: ("yaw",), 2: ("roll", "pitch"), 3: AXES}
"""Thesis case -> faulty wheels."""


def slot(detector: Detector | None, progress: bool = True, curves: str | None = None) -> dict:
    """Overrides of the three detectors for ``detector`` with its default curves per axis
    (one_axis.detector_curves: committed, or the recall curves of the axis's design runs),
    or the files ``curves`` names (``{axis}`` replaced, e.g.
    models/{axis}_envelope_thresholds.npz); None: the diagram's own (the ATDNN, committed
    curves)."""
    if detector is None:
        return {}
    out = {}
    for axis in AXES:
        if curves is None:
            _, path = one_axis.detector_curves(detector, axis, progress=progress)
        else:
            path = curves.format(axis=axis)
            if not os.path.isfile(path):
                raise ValueError(f"{path}: no such threshold curves file (--curves)")
        out.update(detector.overrides(axis, path, three_axis_keys(axis),
                                      slot=f"fdi/detect_{axis}"))
    return out


# ----- isolation (4.1.3) -----
ISOLATION = os.path.join(REPO, "diagrams", "isolation.yaml")
ISOLATION_SETPOINTS = (3.0, 5.0, 7.0)
SCENARIO_DIAGRAM = os.path.join(REPO, "diagrams", "fdi", "three_axis.yaml")
"""The diagram a scenario file (fdi/scenarios/files.py) runs on."""


def isolation_faults() -> list[Fault]:
    """The faults diagrams/isolation.yaml applies (its ``AXIS_KIND_faults`` parameters)."""
    from acsflow.runtime.yamlfile import load_yaml

    return parameters.faults_of(load_yaml(ISOLATION)["parameters"], AXES,
                                parameters.diagram_minutes(ISOLATION))


def isolation(detector: Detector, label: str = "isolation", progress: bool = True) -> Sweep:
    """diagrams/isolation.yaml at every ISOLATION_SETPOINTS with ``detector`` on the wheels."""
    over = slot(detector, progress)
    cases = [{"setpoint_deg": s, **over} for s in ISOLATION_SETPOINTS]
    return simulate(ISOLATION, cases, signals=ACS_SIGNALS + FDI_SIGNALS,
                    label=f"{label}_{detector.name.replace('&', '+')}", progress=progress)


# ----- case studies (4.2) -----
def pattern_path(pattern: str) -> str:
    return os.path.join(REPO, "diagrams", "patterns", f"{pattern}.yaml")


def case_scenario(pattern: str, case: int) -> Scenario:
    """Thesis case ``case`` of ``pattern``: the pattern's yaw faults (its diagram file's
    parameters) on each wheel of CASES[case], the rest of the run the pattern's own."""
    from acsflow.runtime.yamlfile import load_yaml

    path = pattern_path(pattern)
    yaw = parameters.faults_of(load_yaml(path)["parameters"], ("yaw",),
                               parameters.diagram_minutes(path))
    faults = [replace(f, axis=axis) for axis in CASES[case] for f in yaw]
    return Scenario(tuple(Conditions(a) for a in AXES),
                    tuple(sorted(faults, key=lambda f: (f.onset_min, AXES.index(f.axis)))))


def case_study(pattern: str, cases=(1, 2, 3), detector: Detector | None = None,
               progress: bool = True, curves: str | None = None) -> Sweep:
    """The pattern's cases as one batch, its detectors (diagrams/fdi/acs.yaml) in the loop:
    the pattern's own ATDNNs, or ``detector`` with its design curves or ``curves``
    (:func:`slot`)."""
    over = slot(detector, progress, curves)
    name = "" if detector is None else "_" + detector.name.replace("&", "+")
    name += "" if curves is None else "_curves"
    end_min = parameters.diagram_minutes(pattern_path(pattern))
    return simulate(pattern_path(pattern),
                    [{**parameters.acs(case_scenario(pattern, c), end_min), **over}
                     for c in cases],
                    signals=ACS_SIGNALS + FDI_SIGNALS, label=f"case_{pattern}{name}",
                    progress=progress)


def scenario_study(sf: ScenarioFile, detector=None, progress: bool = True,
                   curves: str | None = None):
    """Every scenario of ``sf`` as one batch of diagrams/fdi/three_axis.yaml with its
    detectors in the loop (``detector``, ``curves``: :func:`slot`; None: the ATDNNs with
    the committed curves); the Sweep's cases are the scenarios' parameters."""
    over = slot(detector, progress, curves)
    label = "scenarios_" + os.path.splitext(os.path.basename(sf.path))[0]
    label += "" if curves is None else "_curves"
    return simulate(SCENARIO_DIAGRAM, [{**parameters.acs(s, sf.duration_min, "acs."), **over}
                                       for s in sf.scenarios],
                    60.0 * sf.duration_min, signals=ACS_SIGNALS
                    + FDI_SIGNALS, label=label, progress=progress)


def truth(pattern: str, case: int) -> list[Fault]:
    """Every fault of the case, by onset."""
    return list(case_scenario(pattern, case).faults)


def drifts(sw: Sweep, b: int, limit_deg: float = 90.0, prefix: str = "acs.") -> list[tuple]:
    """(axis, start_min, end_min or None) of every stretch with an attitude error above
    ``limit_deg``; None: not recovered by the record end (fdi/studies/attitude.py)."""
    err = np.abs(attitude.error_deg(sw[prefix + "angle"][b], sw[prefix + "setpoint"][b]))
    out = [(axis, s, e) for i, axis in enumerate(AXES)
           for s, e in attitude.stretches(sw.time_min, err[:, i] > limit_deg)]
    return sorted(out, key=lambda d: d[1])


def lost_min(sw: Sweep, b: int) -> float | None:
    """When the loop was lost for good (the first unrecovered drift), or None."""
    return min((s for _, s, e in drifts(sw, b) if e is None), default=None)


def fault_rows(view: AxisView, b: int, faults: list[Fault], end_min: float) -> list[dict]:
    """Table 4.6 quantities of each fault on one axis (fdi/studies/events.py): the fault,
    its occurrence and recovery; the recovery window ends at the next fault's onset on that
    axis or the record end."""
    t = view.time_min
    out = []
    onsets = sorted(f.onset_min for f in faults)
    for f in sorted(faults, key=lambda f: f.onset_min):
        nxt = [o for o in onsets if o > f.onset_min]
        stop = min(nxt[0] if nxt else end_min, end_min)
        occ, rec = events.fault_events(t, view.filtered[b], view.upper[b], view.lower[b],
                                       f.onset_min, min(f.until_min(), stop), stop)
        out.append({"fault": f, "occurrence": occ, "recovery": rec})
    return out
