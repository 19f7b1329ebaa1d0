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


AXIS_NAMES = {"angle": "axis/body.angle", "setpoint": "axis/setpoint.angle",
              "speed": "axis/wheel.speed", "current": "axis/wheel.current",
              "i_max": "axis/faults.i_max", "v_bus": "axis/faults.v_bus"}
"""Where the panels' signals are in a diagrams/setpoint.yaml sweep."""
ACS_NAMES = {"angle": "acs.angle", "setpoint": "acs.setpoint", "speed": "acs.wheel_speed",
             "current": "acs.wheel_current", "i_max": "acs.i_max", "v_bus": "acs.v_bus"}
"""The same in an acs.yaml-based sweep (3-vectors: pass the axis as ``component``)."""


def axis_series(sw, b: int, residual_f: np.ndarray, upper: np.ndarray, lower: np.ndarray,
                flag: np.ndarray, names: dict = AXIS_NAMES, component: int | None = None) -> dict:
    """The panels of one axis of scenario ``b`` of a sweep (fdi/sweep.py)."""
    def get(key):
        v = sw[names[key]][b]
        return v if component is None else v[:, component]

    return {"fdi.residual": residual_f, "fdi.upper": upper, "fdi.lower": lower,
            "fdi.flag": np.asarray(flag, float),
            "attitude.angle": np.degrees(get("angle")),
            "attitude.setpoint": np.degrees(get("setpoint")),
            "wheel.speed": get("speed"), "motor.current": get("current"),
            "motor.i_max": get("i_max"), "bus.v_bus": get("v_bus")}
