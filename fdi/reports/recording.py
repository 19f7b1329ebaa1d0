"""Rerun recordings of FDI runs, with a blueprint laid out for reading.

Every recording has a tab per run (scenario); in a tab, a grid with one column per axis
and one row per quantity, one unit per view, each view showing the whole run:

    attitude, setpoint [deg]
    per detector: filtered residual, thresholds [µN·m]; fault applied, flag, declared [1]
    wheel speed [rad/s]; motor current, current limit [A]; V_bus [V]   (when recorded)

so a detector's flags sit right under its residual, and two detectors (the demo) stack
their rows. Residuals and bands are in µN·m (``MICRO``): 1e-6 ... 1e-2 N·m read as plain
numbers. Entities are ``/<name>/<run>/<axis>/<panel>/<signal>`` on the ``sim_time``
timeline, every series named with its axis and unit (``yaw filtered residual [µN·m]``).
Written through runtime/streaming.RerunSink (atomic .rrd); ``acsflow run`` of a diagram
with detectors streams the same layout (:func:`fdi_sink`).
"""

from __future__ import annotations

import numpy as np

from acsflow.fdi.plant import AXES

MICRO = 1e6
"""N·m -> µN·m, the unit of residuals and bands in the recordings."""
PANELS = {
    "attitude": ("attitude, setpoint", "deg", {"angle": "attitude", "setpoint": "setpoint"}),
    "residual": ("filtered residual, thresholds", "µN·m",
                 {"filtered": "filtered residual", "upper": "upper threshold",
                  "lower": "lower threshold"}),
    "faults": ("fault applied, flag, declared", "1",
               {"applied": "fault applied", "flag": "fault flag", "declared": "declared"}),
    "wheel": ("wheel speed", "rad/s", {"speed": "wheel speed"}),
    "motor": ("motor current, limit", "A", {"current": "motor current",
                                            "i_max": "current limit"}),
    "bus": ("V_bus", "V", {"v_bus": "V_bus"}),
}
"""Panel kind -> (view title, unit, signal -> series name). A detector's panels are
``<detector>/residual`` and ``<detector>/faults``."""
COLORS = {"angle": (31, 119, 180), "setpoint": (150, 150, 150),
          "filtered": (31, 119, 180), "upper": (214, 39, 40), "lower": (214, 39, 40),
          "applied": (110, 110, 110), "flag": (255, 127, 14), "declared": (214, 39, 40)}
"""Series colours (RGB) as in the PNG figures: measured blue, references grey, band red,
flag orange."""


def residual_range(filtered, upper, lower) -> tuple[float, float]:
    """A residual view's value range [µN·m] (values in µN·m): 1.5x the largest residual
    while the band is settled, plus 2x ``linthresh``; the band right after a setpoint
    change (wide, minutes long) and the start transient are clipped."""
    upper, lower, filtered = (np.asarray(x, float) for x in (upper, lower, filtered))
    lin = linthresh(upper, lower)
    settled = 0.5 * (upper - lower) < lin
    top = 1.5 * float(np.max(np.abs(filtered[settled]), initial=lin)) + 2 * lin
    return -top, top


def linthresh(upper, lower) -> float:
    """A power of ten [µN·m] at least 4x the band's median half-width (values in µN·m)
    [R]: where a residual's scale begins."""
    half = float(np.median(0.5 * (np.asarray(upper) - np.asarray(lower))))
    return float(10.0 ** np.ceil(np.log10(max(4.0 * half, 1e-3))))
NOMINAL = {"v_bus": 8.0, "i_max": 1.0}  # V, A: below them a fault is applied
FLAG_RANGE = (-0.1, 1.1)
"""The value range of the fault views (0/1 series)."""


def kind_of(panel: str) -> str:
    return panel.rpartition("/")[2]


def title(axis: str, panel: str, labels: dict[str, str]) -> str:
    """``yaw, physics CUSUM: filtered residual, thresholds [µN·m]``."""
    head, unit, _ = PANELS[kind_of(panel)]
    det = panel.rpartition("/")[0]
    who = f"{axis}, {labels.get(det, det)}" if det else axis
    return f"{who}: {head} [{unit}]"


def entity(name: str, run: str | None, axis: str, panel: str, signal: str = "") -> str:
    return "/".join(p for p in (f"/{name}", run, axis, panel, signal) if p)


def grid(name: str, run: str | None, panels: dict[str, list[str]], labels: dict[str, str],
         ranges: dict | None = None):
    """The views of one run: a column per axis (``panels``: axis -> its panels, in row
    order), a row per panel; ``ranges[(axis, panel)]``: a view's value range (the fault
    views: FLAG_RANGE)."""
    import rerun.blueprint as rrb

    from acsflow.runtime.streaming import time_series_view

    axes = list(panels)
    rows = list(dict.fromkeys(p for ps in panels.values() for p in ps))
    fixed = {**{(a, p): FLAG_RANGE for a in axes for p in rows if kind_of(p) == "faults"},
             **(ranges or {})}
    views = [time_series_view(entity(name, run, axis, panel), title(axis, panel, labels),
                              y_range=fixed.get((axis, panel)))
             for panel in rows for axis in axes]
    return rrb.Grid(*views, grid_columns=len(axes), name=run or name)


def series_lines(axis: str, panel: str, signal: str):
    """The static name (axis, quantity, unit: ``yaw filtered residual [µN·m]``) and colour
    of one series."""
    import rerun as rr

    _, unit, names = PANELS[kind_of(panel)]
    return rr.SeriesLines(names=[f"{axis} {names[signal]} [{unit}]"],
                          colors=[COLORS.get(signal, (31, 119, 180))])


def detector_panels(det: str, filtered, upper, lower, flag, applied) -> dict[str, dict]:
    """A detector's two panels from its (T,) records [N·m, bool]: residual and band in
    µN·m; fault applied, flag and declarations (1 at the flag's rising edges)."""
    flag = np.asarray(flag, bool)
    rising = flag & ~np.concatenate([[False], flag[:-1]])
    return {f"{det}/residual": {"filtered": MICRO * np.asarray(filtered, float),
                                "upper": MICRO * np.asarray(upper, float),
                                "lower": MICRO * np.asarray(lower, float)},
            f"{det}/faults": {"applied": np.asarray(applied, float),
                              "flag": flag.astype(float), "declared": rising.astype(float)}}


def write(path: str, name: str, time_s: np.ndarray, runs: dict[str, dict[str, dict]],
          labels: dict[str, str] | None = None) -> None:
    """``runs[run][axis][panel][signal] = (T,) series`` (panels: :data:`PANELS`' kinds,
    a detector's as ``<detector>/residual|faults``; ``labels``: detector -> its name in
    the view titles)."""
    import rerun.blueprint as rrb

    from acsflow.runtime.results import Results
    from acsflow.runtime.streaming import RerunSink, blueprint

    labels = {"fdi": "detector", **(labels or {})}
    signals, units, tabs = {}, {}, []
    for run, axes in runs.items():
        ranges = {}
        for axis, panels in axes.items():
            for panel, series in panels.items():
                for sig, values in series.items():
                    key = f"{run}/{axis}/{panel}.{sig}"
                    signals[key] = np.asarray(values, float)[:, None]
                    units[key] = PANELS[kind_of(panel)][1]
                if kind_of(panel) == "residual":
                    ranges[(axis, panel)] = residual_range(series["filtered"],
                                                           series["upper"], series["lower"])
        tabs.append(grid(name, run, {a: list(p) for a, p in axes.items()}, labels, ranges))
    results = Results(np.asarray(time_s, float), signals, units, {})
    sink = RerunSink(name, path=path, blueprint=blueprint(rrb.Tabs(*tabs)))
    try:
        sink.write(results, len(results.time))
        sink.rec.flush()  # the sink's default names go out first: ours win
        for key in signals:   # names with axis and unit (the view names the detector)
            run, axis, rest = key.split("/", 2)
            panel, _, sig = rest.rpartition(".")
            sink.rec.log(entity(name, run, axis, panel, sig), series_lines(axis, panel, sig),
                         static=True)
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


PLANT_PANELS = ("wheel", "motor", "bus")


def axis_series(sw, b: int, names: dict = AXIS_NAMES, component: int | None = None,
                detectors: dict[str, str] | None = None, plant=PLANT_PANELS) -> dict:
    """The panels of one axis of scenario ``b`` of a sweep (fdi/scenarios/sweep.py): the
    attitude, each detector's in-loop filtered residual, band and flag (``detectors``:
    name -> the prefix of its logged outports, default ``{"fdi": names["detect"]}``;
    fdi/decision/views.py), the wheel's panels named in ``plant``."""
    from acsflow.fdi.decision.views import view

    def get(key):
        x = sw[names[key]][b]
        return x if component is None else x[:, component]

    applied = (get("v_bus") < NOMINAL["v_bus"]) | (get("i_max") < NOMINAL["i_max"])
    out = {"attitude": {"angle": np.degrees(get("angle")),
                        "setpoint": np.degrees(get("setpoint"))}}
    for det, prefix in (detectors or {"fdi": names["detect"]}).items():
        v = view(sw, prefix, component)
        out.update(detector_panels(det, v.filtered[b], v.upper[b], v.lower[b], v.flag[b],
                                   applied))
    wheel = {"wheel": {"speed": get("speed")},
             "motor": {"current": get("current"), "i_max": get("i_max")},
             "bus": {"v_bus": get("v_bus")}}
    return {**out, **{p: wheel[p] for p in plant}}


RUN_KEYS = {"angle": "acs.angle", "setpoint": "acs.setpoint", "v_bus": "acs.v_bus",
            "i_max": "acs.i_max", "filtered": "fdi.filtered", "upper": "fdi.upper",
            "lower": "fdi.lower", "flag": "fdi.flag"}
"""What a three-axis run with detectors (diagrams/fdi/acs.yaml) logs for the FDI sink."""
AXIS_RUN_KEYS = {"angle": "axis.angle", "setpoint": "axis.setpoint",
                 "v_bus": "axis/faults.v_bus", "i_max": "axis/faults.i_max",
                 "filtered": "detect.filtered", "upper": "detect.upper",
                 "lower": "detect.lower", "flag": "detect.flag"}
"""The same in a one-axis run (diagrams/fdi/axis.yaml; scalars, one column ``axis``)."""


def run_keys(keys) -> dict | None:
    """The FDI signals a run logging ``keys`` holds (RUN_KEYS, AXIS_RUN_KEYS), or None."""
    keys = set(keys)
    return next((k for k in (RUN_KEYS, AXIS_RUN_KEYS) if set(k.values()) <= keys), None)


def is_fdi_run(keys) -> bool:
    """Does a run logging ``keys`` hold detectors and the signals they watch?"""
    return run_keys(keys) is not None


def _fdi_sink_class():
    from acsflow.runtime.streaming import RerunSink

    class FDISink(RerunSink):
        """The logged signals as RerunSink streams them, and per wheel of every scenario
        ``/<diagram>[/<scenario>]/<axis>/``: ``attitude/{angle,setpoint}`` [deg],
        ``fdi/residual/{filtered,upper,lower}`` [µN·m] and ``fdi/faults/{applied,flag,
        declared}`` (1 while a fault is applied or flagged, 1 at a declaration)."""

        def __init__(self, *args, keys: dict, axes: tuple, layout, **kw):
            super().__init__(*args, blueprint=layout({}), final_blueprint=self.final, **kw)
            self.keys, self.axes, self.layout = keys, axes, layout
            self.last_flag = None
            self.named = False
            self.bands: dict[tuple, list] = {}

        def final(self):
            """The blueprint with each residual view's range (:func:`residual_range` of
            the whole run), sent at close."""
            return self.layout({key: residual_range(*(np.concatenate(c) for c in
                                                      zip(*chunks, strict=True)))
                                for key, chunks in self.bands.items()})

        def write(self, results, filled: int) -> None:
            start = self.sent
            super().write(results, filled)
            if filled <= start:
                return
            rr = self.rr
            index = [rr.TimeColumn("sim_time", duration=results.time[start:filled])]
            get = {}
            for k, v in self.keys.items():
                x = np.asarray(results.signals[v][start:filled], float)
                get[k] = x if x.ndim == 3 else x[:, :, None]   # (T, B, axes)
            flag = get["flag"] > 0.5
            before = (np.zeros_like(flag[:1]) if self.last_flag is None
                      else self.last_flag[None])
            self.last_flag = flag[-1]
            applied = (get["v_bus"] < NOMINAL["v_bus"]) | (get["i_max"] < NOMINAL["i_max"])
            for b, part in enumerate(self.parts):
                for i, axis in enumerate(self.axes):
                    panels = {"attitude": {"angle": np.degrees(get["angle"][:, b, i]),
                                           "setpoint": np.degrees(get["setpoint"][:, b, i])}}
                    panels.update(detector_panels(
                        "fdi", get["filtered"][:, b, i], get["upper"][:, b, i],
                        get["lower"][:, b, i],
                        np.concatenate([before[:, b, i], flag[:, b, i]]),
                        np.concatenate([[False], applied[:, b, i]])))
                    panels["fdi/faults"] = {k: v[1:] for k, v in panels["fdi/faults"].items()}
                    res = panels["fdi/residual"]
                    self.bands.setdefault((part, axis), []).append(
                        (res["filtered"], res["upper"], res["lower"]))
                    for panel, series in panels.items():
                        for sig, values in series.items():
                            path = entity(self.diagram, part, axis, panel, sig)
                            if not self.named:
                                self.rec.log(path, series_lines(axis, panel, sig),
                                             static=True)
                            self.rec.send_columns(path, indexes=index,
                                                  columns=rr.Scalars.columns(
                                                      scalars=np.ascontiguousarray(values)))
            self.named = True

    return FDISink


def fdi_sink(plan, path: str | None = None, url: str | None = None, scenarios=None):
    """The Rerun sink of ``acsflow run`` for a run with detectors (three-axis or one-axis),
    with the FDI blueprint: per scenario a tab, a column per wheel with its attitude and
    setpoint, filtered residual and band, and applied / flagged / declared faults; a last
    tab with every logged signal (one view per block and unit)."""
    import rerun.blueprint as rrb

    from acsflow.runtime.streaming import blueprint, scenario_parts, signal_views

    name = plan.diagram.name
    logged = {s.key: s for s in plan.logged}
    keys = run_keys(logged)
    axes = AXES if keys is RUN_KEYS else ("axis",)
    parts = scenario_parts(scenarios, plan.batch)
    panels = {axis: ["attitude", "fdi/residual", "fdi/faults"] for axis in axes}
    labels = {"fdi": "detector"}
    units = {k: s.unit for k, s in logged.items()}

    def layout(ranges: dict):   # ranges[(part, axis)]: the residual views' value range
        tabs = [grid(name, part, panels, labels,
                     {(a, "fdi/residual"): r for (p, a), r in ranges.items() if p == part})
                for part in parts]
        tabs.append(rrb.Grid(*signal_views(name, list(logged), units, parts),
                             name="logged signals"))
        return blueprint(rrb.Tabs(*tabs))

    return _fdi_sink_class()(name, path=path, url=url, scenarios=scenarios, keys=keys,
                             axes=axes, layout=layout)
