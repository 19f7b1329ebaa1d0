"""Rerun recordings of FDI runs, with a blueprint: one panel group per run and axis.

Each run gets, per axis, the filtered residual with its threshold curves and the fault
flag, the attitude with its setpoint (deg), the wheel speed (rad/s), the motor current (A)
and V_bus (V), under ``/<name>/<run>/<axis>/...`` on the ``sim_time`` timeline. Written
through runtime/streaming.RerunSink (atomic .rrd).
"""

from __future__ import annotations

import numpy as np

from acsflow.fdi.plant import AXES

PANELS = (("fdi", "filtered residual, thresholds, fault flag"),
          ("attitude", "attitude and setpoint (deg)"), ("wheel", "wheel speed (rad/s)"),
          ("motor", "motor current (A) and current limit"), ("bus", "V_bus (V)"))


def write(path: str, name: str, time_s: np.ndarray, runs: dict[str, dict[str, dict]]) -> None:
    """``runs[run][axis][panel.signal] = (T,) series``, panel one of PANELS' names."""
    import rerun.blueprint as rrb

    from acsflow.runtime.results import Results
    from acsflow.runtime.streaming import RerunSink

    signals, tabs = {}, []
    for run, axes in runs.items():
        views = []
        for axis, series in axes.items():
            for key, values in series.items():
                panel, _, sig = key.partition(".")
                signals[f"{run}/{axis}/{panel}.{sig}"] = np.asarray(values, float)[:, None]
            views += [rrb.TimeSeriesView(origin=f"/{name}/{run}/{axis}/{panel}",
                                         name=f"{axis}: {title}")
                      for panel, title in PANELS
                      if any(k.startswith(panel + ".") for k in series)]
        tabs.append(rrb.Vertical(*views, name=run))
    blueprint = rrb.Blueprint(rrb.Tabs(*tabs))
    results = Results(np.asarray(time_s, float), signals, {}, {})
    sink = RerunSink(name, path=path, blueprint=blueprint)
    try:
        sink.write(results, len(results.time))
    finally:
        sink.close(results)


AXIS_NAMES = {"angle": "axis.angle", "setpoint": "axis.setpoint", "speed": "axis.wheel_speed",
              "current": "axis/wheel.current", "i_max": "axis/faults.i_max",
              "v_bus": "axis/faults.v_bus", "detect": "detect."}
"""Where the panels' signals are in a diagrams/fdi/axis.yaml sweep (fdi/studies/one_axis.py
SIGNALS)."""
ACS_NAMES = {"angle": "acs.angle", "setpoint": "acs.setpoint", "speed": "acs.wheel_speed",
             "current": "acs.wheel_current", "i_max": "acs.i_max", "v_bus": "acs.v_bus",
             "detect": "fdi."}
"""The same in a run with diagrams/fdi/acs.yaml (3-vectors: pass the axis as ``component``)."""


def axis_series(sw, b: int, names: dict = AXIS_NAMES, component: int | None = None) -> dict:
    """The panels of one axis of scenario ``b`` of a sweep (fdi/scenarios/sweep.py): the detector's
    in-loop filtered residual, band and flag (fdi/decision/views.py), the plant's signals."""
    from acsflow.fdi.decision.views import view

    v = view(sw, names["detect"], component)

    def get(key):
        x = sw[names[key]][b]
        return x if component is None else x[:, component]

    return {"fdi.residual": v.filtered[b], "fdi.upper": v.upper[b], "fdi.lower": v.lower[b],
            "fdi.flag": v.flag[b].astype(float),
            "attitude.angle": np.degrees(get("angle")),
            "attitude.setpoint": np.degrees(get("setpoint")),
            "wheel.speed": get("speed"), "motor.current": get("current"),
            "motor.i_max": get("i_max"), "bus.v_bus": get("v_bus")}


RUN_KEYS = {"angle": "acs.angle", "setpoint": "acs.setpoint", "v_bus": "acs.v_bus",
            "i_max": "acs.i_max", "filtered": "fdi.filtered", "upper": "fdi.upper",
            "lower": "fdi.lower", "flag": "fdi.flag"}
"""What a three-axis run with detectors (diagrams/fdi/acs.yaml) logs for :class:`FDISink`."""
NOMINAL = {"v_bus": 8.0, "i_max": 1.0}  # V, A: below them a fault is applied


def is_fdi_run(keys) -> bool:
    """Does a run logging ``keys`` hold the three detectors and the ACS signals they watch?"""
    return set(RUN_KEYS.values()) <= set(keys)


def _fdi_sink_class():
    from acsflow.runtime.streaming import RerunSink

    class FDISink(RerunSink):
        """The logged signals as RerunSink streams them, and per wheel of every scenario
        ``/<diagram>[/<scenario>]/<axis>/``: ``attitude/{angle,setpoint}`` [deg],
        ``fdi/{residual,upper,lower}`` (the filtered residual and its band, N·m) and
        ``faults/{applied,flag,declared}`` (1 while a fault is applied or flagged, 1 at a
        declaration), with a blueprint of three views per wheel, a tab per scenario."""

        def __init__(self, *args, **kw):
            super().__init__(*args, **kw)
            self.last_flag = None

        def write(self, results, filled: int) -> None:
            start = self.sent
            super().write(results, filled)
            if filled <= start:
                return
            rr = self.rr
            index = [rr.TimeColumn("sim_time", duration=results.time[start:filled])]
            get = {k: np.asarray(results.signals[v][start:filled], float)
                   for k, v in RUN_KEYS.items()}
            flag = get["flag"] > 0.5
            before = (np.zeros_like(flag[:1]) if self.last_flag is None
                      else self.last_flag[None])
            rising = flag & ~np.concatenate([before, flag[:-1]])
            self.last_flag = flag[-1]
            applied = (get["v_bus"] < NOMINAL["v_bus"]) | (get["i_max"] < NOMINAL["i_max"])
            series = {"attitude/angle": np.degrees(get["angle"]),
                      "attitude/setpoint": np.degrees(get["setpoint"]),
                      "fdi/residual": get["filtered"], "fdi/upper": get["upper"],
                      "fdi/lower": get["lower"], "faults/applied": applied.astype(float),
                      "faults/flag": flag.astype(float), "faults/declared": rising.astype(float)}
            for b, part in enumerate(self.parts):
                for i, axis in enumerate(AXES):
                    for name, values in series.items():
                        self.rec.send_columns(
                            _axis_path(self.diagram, part, axis, name), indexes=index,
                            columns=rr.Scalars.columns(
                                scalars=np.ascontiguousarray(values[:, b, i])))

    return FDISink


def _axis_path(diagram: str, part, axis: str, name: str) -> str:
    return f"/{diagram}" + (f"/{part}" if part is not None else "") + f"/{axis}/{name}"


def fdi_sink(plan, path: str | None = None, url: str | None = None, scenarios=None):
    """The Rerun sink of ``acsflow run`` for a three-axis run with detectors, with the FDI
    blueprint: per scenario a tab, per wheel its attitude and setpoint, filtered residual
    and band, and applied / flagged / declared faults."""
    import rerun.blueprint as rrb

    from acsflow.runtime.streaming import scenario_parts

    name = plan.diagram.name
    parts = scenario_parts(scenarios, plan.batch)
    titles = {"attitude": "attitude, setpoint (deg)",
              "fdi": "filtered residual, band (N m)",
              "faults": "fault applied, flag, declared"}
    tabs = [rrb.Vertical(*[rrb.TimeSeriesView(origin=_axis_path(name, part, axis, view),
                                              name=f"{axis}: {title}")
                           for axis in AXES for view, title in titles.items()],
                         name=part or name) for part in parts]
    sink = _fdi_sink_class()(name, path=path, url=url,
                             blueprint=rrb.Blueprint(rrb.Tabs(*tabs), collapse_panels=True),
                             scenarios=scenarios)
    return sink
