"""The recovery campaign: a 4-wheel pyramid, every wheel x fault class x attitude profile,
recovery on and off, detectors and identification in the loop (docs/recovery.md).

Every run is diagrams/arrays/pyramid4_fdi.yaml (acs_array4.yaml on the pyramid, a physics
CUSUM detector and FaultIdentifier per wheel, their flags and capabilities wired to the
Reconfiguration; ``acs.recovery`` switches it). A run holds its attitude (``hold``) or
slews yaw by 10 deg while the fault acts (``slew``); the fault starts at ONSET_MIN and ends
at REMOVAL_MIN (a total loss never ends). Fault-free runs of each profile give the
false-alarm hours. Scored per run from the logged 6-s signals:

* declarations: rising edges of a wheel's flag; on the faulty wheel between onset and
  removal + GRACE_MIN the detection, elsewhere a wrong-wheel declaration (another wheel's
  fault acting) or a false alarm (none acting; per 1000 wheel-hours);
* pointing: the largest angle of a body axis from its command (acs.pointing) from the
  declaration to the end, outside SLEW_MASK_MIN after each commanded setpoint change (the
  slew's own transient, the same in a healthy run); beside it the pointing at the
  declaration's own sample (what the recovery starts from: no recovery acting at the
  declaration can bring the maximum below it);
* recovered: the first time after the declaration from which the pointing stays within
  RECOVERED_DEG for HOLD_MIN; reported as minutes after the onset.

The small campaign (the default) is 4 wheels x 7 classes x 2 profiles x 2 = 112 faulty runs
plus 4 fault-free, 60 min each, one batch; ``full=True`` adds two more values per class and
a second pair of roll/pitch setpoints (4 wheels x 17 faults x 2 profiles x 2 setpoints x 2
= 544 faulty runs + 8 fault-free). **[R]** every constant below.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from acsflow.fdi.scenarios import files, parameters
from acsflow.fdi.scenarios.sweep import simulate
from acsflow.fdi.vocabulary import CLASSES, Conditions, Fault, Scenario

DIAGRAM = files.ARRAYS["pyramid4"]
WHEELS = ("w1", "w2", "w3", "w4")
DURATION_MIN = 60.0
ONSET_MIN = 10.0
REMOVAL_MIN = 45.0
SLEW_MIN = 25.0
GRACE_MIN = 10.0
SLEW_MASK_MIN = 5.0
RECOVERED_DEG = 0.1
HOLD_MIN = 5.0
SIGNALS = ("acs.pointing", "acs.setpoint", "acs.wheel_speed", "acs.weight", "acs.v_bus",
           "acs.i_max", "flag.y", "capability.y", "v_bus.y", "i_max.y", "identifiable.y",
           "kind.y", "residual.y")


def _classes(full: bool) -> list[tuple[str, str, float]]:
    """(class, kind, value) of every fault run: a quarter into each of vocabulary.CLASSES'
    ranges (full: also the middle and three quarters in), skipping V_bus values in the
    wheel model's invalid band [1, 1.6) V (EMFTorqueLimiting), and the total loss."""
    out = []
    fractions = (0.25, 0.5, 0.75) if full else (0.25,)
    for kind, classes in CLASSES.items():
        for name, (lo, hi) in classes.items():
            values = [round(lo + f * (hi - lo), 3) for f in fractions]
            out += [(f"{kind} {name}", kind, v) for v in values
                    if not (kind == "vbus" and 1.0 <= v < 1.6)]
    return out + [("loss", "loss", 0.0)]


PROFILES = {"hold": [(0.0, 5.0)], "slew": [(0.0, 5.0), (SLEW_MIN, -5.0)]}
"""Yaw setpoint schedules [(t_min, deg)]; roll 2.5 and pitch -5 deg held."""


@dataclass(frozen=True)
class Run:
    """One scenario: ``wheel`` (None: fault-free), fault ``label``/``kind``/``value``,
    attitude ``profile``, ``recovery`` on/off, ``roll``/``pitch`` setpoints (deg)."""

    wheel: str | None
    label: str
    kind: str
    value: float
    profile: str
    recovery: bool
    roll: float = 2.5
    pitch: float = -5.0

    @property
    def removal_min(self) -> float:
        return DURATION_MIN if self.kind == "loss" else REMOVAL_MIN

    def scenario(self) -> Scenario:
        """The run as a scenario: roll and pitch held, yaw's profile, the fault (a loss
        never removed) on ``wheel``."""
        yaw = PROFILES[self.profile]
        axes = (Conditions("roll", self.roll), Conditions("pitch", self.pitch),
                Conditions("yaw", yaw[0][1], tuple(t for t, _ in yaw[1:]),
                           tuple(d for _, d in yaw[1:])))
        faults = () if self.wheel is None else (Fault(
            self.wheel, self.kind, self.value, ONSET_MIN,
            None if self.kind == "loss" else REMOVAL_MIN),)
        return Scenario(axes, faults, duration_min=DURATION_MIN,
                        wheels=tuple(Conditions(w) for w in WHEELS))


def run_parameters(todo: list[Run]) -> list[dict]:
    """Parameters of diagrams/arrays/pyramid4_fdi.yaml for the runs (one fault row per
    wheel and kind, recovery on/off)."""
    out = parameters.batch([r.scenario() for r in todo], parameters.acs, DURATION_MIN,
                           rows=1, prefix="acs.")
    return [{**p, "acs.recovery": r.recovery} for p, r in zip(out, todo, strict=True)]


def runs(full: bool = False) -> list[Run]:
    """The campaign's scenarios, faulty ones first, then the fault-free ones."""
    setpoints = ((2.5, -5.0), (-7.5, 3.0)) if full else ((2.5, -5.0),)
    out = [Run(w, label, kind, value, prof, rec, roll, pitch)
           for w in WHEELS for label, kind, value in _classes(full) for prof in PROFILES
           for roll, pitch in setpoints for rec in (True, False)]
    return out + [Run(None, "none", "none", 0.0, prof, rec, roll, pitch)
                  for prof in PROFILES for roll, pitch in setpoints for rec in (True, False)]


def campaign_sweep(full: bool = False, progress: bool = True):
    """The campaign's runs and their batched, cached simulation."""
    todo = runs(full)
    sw = simulate(DIAGRAM, run_parameters(todo), DURATION_MIN * 60.0,
                  signals=SIGNALS, label="recovery_full" if full else "recovery",
                  progress=progress)
    return todo, sw


def rising(flag: np.ndarray) -> np.ndarray:
    """Indices where a 0/1 series rises (its first sample counts if up)."""
    up = flag > 0.5
    return np.flatnonzero(up & ~np.concatenate([[False], up[:-1]]))


def _masked(t_min: np.ndarray, run: Run) -> np.ndarray:
    """True outside the SLEW_MASK_MIN after each commanded setpoint change."""
    ok = np.ones(t_min.shape, bool)
    for t, _ in PROFILES[run.profile][1:]:
        ok &= ~((t_min >= t) & (t_min < t + SLEW_MASK_MIN))
    return ok


@dataclass
class RunScore:
    """One run's numbers (times in min, angles in deg; None: not applicable)."""

    run: Run
    declared_min: float | None = None
    wrong_wheel: int = 0
    false_alarms: int = 0
    healthy_hours: float = 0.0
    max_pointing_deg: float | None = None
    at_declaration_deg: float | None = None
    recovered_min: float | None = None
    v_bus: float | None = None
    i_max: float | None = None
    identifiable: bool = False


def score(run: Run, t_min: np.ndarray, b: int, sw) -> RunScore:
    """Score scenario ``b`` (fdi/studies/recovery.py module docstring)."""
    s = RunScore(run)
    flags = sw["flag.y"][b]
    dt_h = (t_min[1] - t_min[0]) / 60.0
    for i, w in enumerate(WHEELS):
        edges = t_min[rising(flags[:, i])]
        if w == run.wheel:
            mine = edges[(edges >= ONSET_MIN) & (edges <= run.removal_min + GRACE_MIN)]
            s.declared_min = float(mine[0]) if mine.size else None
            s.false_alarms += int(np.sum((edges < ONSET_MIN)
                                         | (edges > run.removal_min + GRACE_MIN)))
            s.healthy_hours += dt_h * float(np.sum((t_min < ONSET_MIN)
                                                   | (t_min > run.removal_min + GRACE_MIN)))
            continue
        acting = (edges >= ONSET_MIN) & (edges <= run.removal_min + GRACE_MIN) & (
            run.wheel is not None)
        s.wrong_wheel += int(np.sum(acting))
        s.false_alarms += int(np.sum(~acting))
        s.healthy_hours += dt_h * (t_min.size if run.wheel is None else float(np.sum(
            (t_min < ONSET_MIN) | (t_min > run.removal_min + GRACE_MIN))))
    if s.declared_min is None:
        return s
    point = np.degrees(np.max(np.abs(sw["acs.pointing"][b]), axis=-1))
    after = (t_min >= s.declared_min) & _masked(t_min, run)
    s.max_pointing_deg = float(point[after].max()) if after.any() else None
    s.at_declaration_deg = float(point[np.searchsorted(t_min, s.declared_min)])
    good = (point <= RECOVERED_DEG) | ~_masked(t_min, run)
    steps = int(round(HOLD_MIN / (t_min[1] - t_min[0])))
    for k in np.flatnonzero(t_min >= s.declared_min):
        if k + steps <= t_min.size and good[k:k + steps].all():
            s.recovered_min = float(t_min[k] - ONSET_MIN)
            break
    end = min(int(np.searchsorted(t_min, run.removal_min)) - 1, t_min.size - 1)
    i = WHEELS.index(run.wheel)
    s.identifiable = bool(sw["identifiable.y"][b][end, i] > 0.5)
    s.v_bus = float(sw["v_bus.y"][b][end, i])
    s.i_max = float(sw["i_max.y"][b][end, i])
    return s


def scores(todo: list[Run], sw) -> list[RunScore]:
    t_min = np.asarray(sw.time_s) / 60.0
    return [score(r, t_min, b, sw) for b, r in enumerate(todo)]


def identification_error(s: RunScore) -> float | None:
    """|identified − true| at the fault's end (V for a bus fault or a loss, A for a current
    limit) of a detected run the identification calls identifiable, else None."""
    if s.declared_min is None or not s.identifiable:
        return None
    if s.run.kind == "current":
        return abs(s.i_max - s.run.value)
    return abs(s.v_bus - s.run.value)


def _median(values) -> str:
    v = [x for x in values if x is not None]
    return f"{np.median(v):.1f}" if v else "-"


def _deg(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f} deg"


def table(scored: list[RunScore]) -> str:
    """The markdown table: per fault class, recovery on vs off."""
    lines = ["| fault class | recovery | detected | wrong-wheel decl. | false alarms (per 1000 "
             "wheel-h) | max pointing after decl. (deg, max / median) | runs <= 0.5 deg | "
             "pointing at decl. (deg, max) | median onset -> recovered (min) | "
             "identification error (median / p90) | not identifiable |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    labels = list(dict.fromkeys(s.run.label for s in scored if s.run.wheel))
    for label in labels:
        for rec in (True, False):
            group = [s for s in scored if s.run.label == label and s.run.recovery == rec]
            det = [s for s in group if s.declared_min is not None]
            pts = [s.max_pointing_deg for s in det if s.max_pointing_deg is not None]
            within = sum(p <= 0.5 for p in pts)
            worst = f"{max(pts):.2f} / {np.median(pts):.2f}" if pts else "-"
            at = [s.at_declaration_deg for s in det if s.at_declaration_deg is not None]
            at_decl = f"{max(at):.2f}" if at else "-"
            errs = [e for e in map(identification_error, det) if e is not None]
            unit = "A" if group[0].run.kind == "current" else "V"
            ident = f"{np.median(errs):.3f} / {np.percentile(errs, 90):.3f} {unit}" if errs \
                else "-"
            alarms = sum(s.false_alarms for s in group)
            hours = sum(s.healthy_hours for s in group)
            lines.append(f"| {label} | {'on' if rec else 'off'} | {len(det)}/{len(group)} | "
                         f"{sum(s.wrong_wheel for s in group)} | {alarms} "
                         f"({1000.0 * alarms / max(hours, 1e-9):.1f}) | {worst} | "
                         f"{within}/{len(pts)} | {at_decl} | "
                         f"{_median(s.recovered_min for s in det)} "
                         f"({sum(s.recovered_min is not None for s in det)}/{len(det)}) | "
                         f"{ident} | {len(det) - len(errs)}/{len(det)} |")
    return "\n".join(lines)


def summary(scored: list[RunScore]) -> dict:
    """Campaign totals: wrong-wheel declarations, false alarms per 1000 wheel-hours, the
    pointing and recovery times with recovery on and off."""
    out = {"runs": len(scored), "wrong_wheel": sum(s.wrong_wheel for s in scored),
           "false_alarms": sum(s.false_alarms for s in scored),
           "healthy_wheel_hours": sum(s.healthy_hours for s in scored)}
    out["false_alarms_per_1000_h"] = 1000.0 * out["false_alarms"] / max(
        out["healthy_wheel_hours"], 1e-9)
    for rec in (True, False):
        det = [s for s in scored if s.run.wheel and s.run.recovery == rec
               and s.max_pointing_deg is not None]
        key = "on" if rec else "off"
        out[f"max_pointing_{key}"] = max((s.max_pointing_deg for s in det), default=None)
        out[f"within_half_deg_{key}"] = (sum(s.max_pointing_deg <= 0.5 for s in det), len(det))
        rec_t = [s.recovered_min for s in det if s.recovered_min is not None]
        out[f"median_recovered_{key}"] = float(np.median(rec_t)) if rec_t else None
    return out


def plot(scored: list[RunScore], path: str) -> None:
    """Max pointing error after the declaration per fault class, recovery on vs off."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from acsflow.runtime.results import atomic_write

    labels = list(dict.fromkeys(s.run.label for s in scored if s.run.wheel))
    fig, ax = plt.subplots(figsize=(9, 4))
    for j, (rec, colour) in enumerate(((True, "tab:green"), (False, "tab:red"))):
        for k, label in enumerate(labels):
            pts = [s.max_pointing_deg for s in scored if s.run.label == label
                   and s.run.recovery == rec and s.max_pointing_deg is not None]
            ax.scatter([k + (j - 0.5) * 0.3] * len(pts), pts, s=14, color=colour,
                       label=("recovery on" if rec else "recovery off") if k == 0 else None)
    ax.axhline(0.5, color="k", lw=0.8, ls="--")
    ax.set_yscale("log")
    ax.set_xticks(range(len(labels)), labels, rotation=20, fontsize=8)
    ax.set_ylabel("max pointing error after declaration (deg)")
    ax.set_title("4-wheel pyramid: every wheel x fault class x hold/slew")
    ax.legend(fontsize=8)
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=90))
    plt.close(fig)


def recording(todo: list[Run], sw, path: str, picks: list[int], names=None) -> None:
    """A Rerun recording of the runs ``picks`` (tab ``names``, default from the runs): per
    run the four wheels' speeds, their flags, the allocation weights (the reconfiguration),
    the identified capabilities and the pointing error, each view over the whole run."""
    import rerun.blueprint as rrb

    from acsflow.runtime.results import Results
    from acsflow.runtime.streaming import RerunSink, blueprint, time_series_view

    panels = (("speed", "acs.wheel_speed", "wheel speeds (rad/s)", 1.0),
              ("flag", "flag.y", "declarations (flags)", 1.0),
              ("weight", "acs.weight", "reconfiguration: allocation weights", 1.0),
              ("capability", "capability.y", "identified capability", 1.0))
    signals, tabs = {}, []
    for j, b in enumerate(picks):
        r = todo[b]
        name = names[j] if names else f"{r.wheel or 'healthy'}_{r.label.replace(' ', '_')}_" \
            f"{r.profile}_{'rec' if r.recovery else 'norec'}"
        views = []
        for panel, key, title, scale in panels:
            for i, w in enumerate(WHEELS):
                signals[f"{name}/{panel}/{w}"] = scale * sw[key][b][:, i][:, None]
            views.append(time_series_view(f"/recovery/{name}/{panel}", title))
        point = np.degrees(sw["acs.pointing"][b])
        for i, axis in enumerate(("x", "y", "z")):
            signals[f"{name}/pointing/{axis}"] = point[:, i][:, None]
        views.append(time_series_view(f"/recovery/{name}/pointing",
                                      "pointing error per body axis (deg)"))
        tabs.append(rrb.Vertical(*views, name=name))
    results = Results(np.asarray(sw.time_s, float), signals, {}, {})
    sink = RerunSink("recovery", path=path, blueprint=blueprint(rrb.Tabs(*tabs)))
    try:
        sink.write(results, len(results.time))
    finally:
        sink.close(results)


def scenario_file_sweep(sf, progress: bool = True):
    """An array scenario file (fdi/scenarios/files.py, ``array:``) simulated as one batch."""
    label = "array_" + os.path.splitext(os.path.basename(sf.path))[0]
    cases = parameters.batch(sf.scenarios, parameters.acs, sf.duration_min, prefix="acs.")
    return simulate(sf.array, cases, 60.0 * sf.duration_min, signals=SIGNALS, label=label,
                    progress=progress)


def scenario_report(sf, sw) -> str:
    """Per scenario: every declaration (wheel, time) against the true faults, the pointing
    after the first declaration, and what the identification says at each fault's end."""
    t_min = np.asarray(sw.time_s) / 60.0
    lines = [f"# Scenarios of {sf.path} on {os.path.basename(sf.array)}", ""]
    for b, sc in enumerate(sf.scenarios):
        lines += [f"## {sc.name}", ""]
        for f in sc.faults:
            until = "min on (never removed)" if f.removal_min is None else \
                f"to {f.removal_min:g} min"
            lines.append(f"- fault {f.axis}: {f.kind} {f.value:g} from {f.onset_min:g} {until}")
        first = None
        for i, w in enumerate(sf.wheels):
            for k in rising(sw["flag.y"][b][:, i]):
                t = float(t_min[k])
                hit = [f for f in sc.faults if f.axis == w and f.covers(t, GRACE_MIN)]
                lines.append(f"- declared {w} at {t:.1f} min: "
                             f"{'its fault' if hit else 'NO FAULT on this wheel'}")
                first = t if first is None else min(first, t)
        for f in sc.faults:
            i = sf.wheels.index(f.axis)
            end = min(int(np.searchsorted(t_min, f.until_min(sf.duration_min))) - 1,
                      t_min.size - 1)
            if sw["identifiable.y"][b][end, i] > 0.5:
                lines.append(f"- identified {f.axis} at {t_min[end]:.1f} min: V_bus "
                             f"{sw['v_bus.y'][b][end, i]:.2f} V, i_max "
                             f"{sw['i_max.y'][b][end, i]:.3f} A, kind "
                             f"{int(sw['kind.y'][b][end, i])} (1 V_bus, 2 current, 0 open)")
            else:
                lines.append(f"- {f.axis}: not identifiable at {t_min[end]:.1f} min")
        point = np.degrees(np.max(np.abs(sw["acs.pointing"][b]), axis=-1))
        if first is not None:
            lines.append(f"- max pointing error after {first:.1f} min: "
                         f"{point[t_min >= first].max():.3f} deg")
        lines.append("")
    return "\n".join(lines)


def file_recording(sf, sw, path: str) -> None:
    """The scenario file's runs in one Rerun recording (recording's blueprint)."""
    recording([Run(None, sc.name, "file", 0.0, "hold", True) for sc in sf.scenarios], sw, path,
              list(range(len(sf.scenarios))), [sc.name for sc in sf.scenarios])


def report(full: bool = False, out: str = os.path.join("out", "fdi"), progress: bool = True,
           docs_png: str | None = None) -> str:
    """Run (or read back) the campaign; write the table, plot, CSV and recording; return
    the markdown."""
    todo, sw = campaign_sweep(full, progress)
    scored = scores(todo, sw)
    tot = summary(scored)
    os.makedirs(out, exist_ok=True)
    stem = os.path.join(out, "recovery_full" if full else "recovery")
    plot(scored, docs_png or stem + ".png")
    picks = [b for b, r in enumerate(todo) if r.wheel == "w2" and r.profile == "slew"
             and r.label in ("loss", "current large")]
    recording(todo, sw, stem + ".rrd", picks)
    with open(stem + ".csv", "w") as fh:
        fh.write("wheel,class,value,profile,recovery,declared_min,wrong_wheel,false_alarms,"
                 "max_pointing_deg,recovered_min,identifiable,v_bus,i_max\n")
        for s in scored:
            r = s.run
            fh.write(f"{r.wheel},{r.label},{r.value},{r.profile},{int(r.recovery)},"
                     f"{s.declared_min},{s.wrong_wheel},{s.false_alarms},{s.max_pointing_deg},"
                     f"{s.recovered_min},{int(s.identifiable)},{s.v_bus},{s.i_max}\n")
    n_faulty = sum(r.wheel is not None for r in todo)
    text = "\n".join([
        f"{len(todo)} runs of {DURATION_MIN:g} min ({n_faulty} with a fault on one wheel at "
        f"{ONSET_MIN:g} min, removed at {REMOVAL_MIN:g} min, a loss never), 4-wheel pyramid, "
        "physics CUSUM + identification per wheel.", "",
        f"- wrong-wheel declarations: {tot['wrong_wheel']}",
        f"- false alarms: {tot['false_alarms']} in {tot['healthy_wheel_hours']:.0f} healthy "
        f"wheel-hours ({tot['false_alarms_per_1000_h']:.2f} per 1000 wheel-hours)",
        f"- max pointing error after the declaration: recovery on {_deg(tot['max_pointing_on'])}"
        f" ({tot['within_half_deg_on'][0]}/{tot['within_half_deg_on'][1]} runs <= 0.5 deg), "
        f"off {_deg(tot['max_pointing_off'])} ({tot['within_half_deg_off'][0]}/"
        f"{tot['within_half_deg_off'][1]})",
        f"- median onset -> recovered pointing (<= {RECOVERED_DEG} deg for {HOLD_MIN:g} min): "
        f"on {_median([tot['median_recovered_on']])} min, "
        f"off {_median([tot['median_recovered_off']])} min", "",
        table(scored), ""])
    with open(stem + ".md", "w") as fh:
        fh.write(text)
    return text
