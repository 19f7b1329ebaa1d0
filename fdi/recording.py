"""Rerun recordings of FDI runs, with a blueprint: one panel group per run and axis.

Each run gets, per axis, the filtered residual with its threshold curves and the fault
flag, the attitude with its setpoint (deg), the wheel speed (rad/s), the motor current (A)
and V_bus (V), under ``/<name>/<run>/<axis>/...`` on the ``sim_time`` timeline. Written
through runtime/streaming.RerunSink (atomic .rrd).
"""

from __future__ import annotations

import numpy as np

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
"""Where the panels' signals are in a diagrams/fdi/axis.yaml sweep (fdi/study.py SIGNALS)."""
ACS_NAMES = {"angle": "acs.angle", "setpoint": "acs.setpoint", "speed": "acs.wheel_speed",
             "current": "acs.wheel_current", "i_max": "acs.i_max", "v_bus": "acs.v_bus",
             "detect": "fdi."}
"""The same in a run with diagrams/fdi/acs.yaml (3-vectors: pass the axis as ``component``)."""


def axis_series(sw, b: int, names: dict = AXIS_NAMES, component: int | None = None) -> dict:
    """The panels of one axis of scenario ``b`` of a sweep (fdi/sweep.py): the detector's
    in-loop filtered residual, band and flag (fdi/views.py), the plant's signals."""
    from acsflow.fdi.views import view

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
