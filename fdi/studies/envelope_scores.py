"""Scoring the detectors over the operating envelope (docs/envelope.md's numbers).

Detectors: the physics observer (fdi/observers/physics.py, models/physics*.npz) with the 20-min rule
or the CUSUM decision, and, for comparison, the committed thesis ATDNN, linear model and
baseline with their committed threshold curves (models/AXIS*_thresholds.npz, designed on
the thesis's narrow data). Run sets (fdi/scenarios/envelope.yaml, fdi/studies/envelope_runs.py):

* ``unseen``: fault-free envelope runs, seeds 2 and up, 24 x 3000 min each (1200
  axis-hours per seed), never used in the design (seed 1);
* ``thesis``: thesis conditions, every axis x the section 4.1 faults at t = 100 min;
* ``faults``: 54 envelope runs of 1000 min, seed 3, one fault each at 200-600 min.

``python -m acsflow.fdi.studies.envelope_scores`` prints every table; :func:`score` is the hook a
campaign calls on any decision's flags.
"""

from __future__ import annotations

import argparse
import functools
import os
from dataclasses import dataclass

import numpy as np

from acsflow.blocks.detection import moving_average_records, since_change_records
from acsflow.fdi import plant
from acsflow.fdi.decision.thresholds import Thresholds
from acsflow.fdi.observers import physics
from acsflow.fdi.scenarios import envelope
from acsflow.fdi.studies import envelope_runs
from acsflow.fdi.studies import physics_design as design
from acsflow.runtime.manifest import REPO

MODELS = os.path.join(REPO, "models")
UNSEEN_N = 24
DETECTOR_FILE = os.path.join(REPO, "diagrams", "fdi", "detectors", "physics_cusum.yaml")


def _cusum_params() -> dict:
    from acsflow.runtime.yamlfile import load_yaml

    par = load_yaml(DETECTOR_FILE)["parameters"]
    return {"k": float(par["k"]), "h": float(par["h"])}


CUSUM_PARAMS = _cusum_params()
"""k and h of diagrams/fdi/detectors/physics_cusum.yaml, their one home (set there from
``python -m acsflow.fdi.studies.physics_design``'s design)."""


@dataclass(frozen=True)
class Score:
    """Per run: first flag after the onset (min, NaN: none), any flag before it."""

    delay_min: np.ndarray
    false_before: np.ndarray


def score(flag: np.ndarray, time_min: np.ndarray, onset_min: np.ndarray) -> Score:
    """Delays and false alarms of flags (B, T) at ``time_min`` for faults at ``onset_min``
    (B,; inf for fault-free runs)."""
    onset = np.asarray(onset_min, float)[:, None]
    flag = flag.astype(bool)
    after = flag & (time_min[None, :] >= onset)
    first = np.where(after.any(1), time_min[np.argmax(after, 1)], np.nan)
    return Score(first - onset[:, 0], (flag & (time_min[None, :] < onset)).any(1))


# ----- residuals and decisions of every detector -----
def physics_model() -> dict:
    return physics.read_model(os.path.join(MODELS, "physics.npz"))


def residual_of(name: str, axis: str, command, torque, speed, temperature_c,
                sample_s: float = 6.0, clipped=None, known: bool = True) -> np.ndarray:
    """(B, T) residual of detector ``name`` on ``axis`` from logged 6-s records: command
    [V], torque [N·m], sampled speed [rad/s], bearing temperature (B,) [degC] and the 6-s
    average of the ±5 V clipped command (None: the average clipped).

    The envelope study's post-processing of logged telemetry: its runs are plant only
    (diagrams/fdi/envelope_axis.yaml), so each detector's generator runs here on the
    records with the arithmetic of its block (diagrams/fdi/detectors/NAME.yaml): physics
    :func:`fdi.observers.physics.residual_records` (PhysicsWheelObserver; ``known``: temperature
    telemetered), atdnn and atdnn_envelope (models/AXIS.npz, AXIS_envelope.npz; the latter
    on the clipped command) the batched recall of fdi/observers/recall.py (ATDNNObserver),
    linear the averaged model of fdi/observers/linear.py (LinearWheelObserver) on the
    referenced clipped command, baseline the referenced command [V] (TrimReference). [To be
    moved into the loop: a detector slot in envelope_axis.yaml.]"""
    from acsflow.fdi.observers import inputs

    command, torque = np.asarray(command, float), np.asarray(torque, float)
    temps = np.broadcast_to(np.asarray(temperature_c, float), command.shape[:1])
    clipped = np.clip(command, -5.0, 5.0) if clipped is None else np.asarray(clipped, float)
    if name == "physics":
        m = physics_model()
        return physics.residual_records(clipped, torque, speed, temps, m["c_tau"], m["c_u"],
                                        temperature_known=known)
    if name == "baseline":
        return inputs.exo("referenced", command, speed, temps)[..., 0]
    if name in ("atdnn", "atdnn_envelope"):
        from acsflow.fdi.observers.detectors import COMMAND_INPUT, TRAINED
        from acsflow.fdi.observers.model import load_model
        from acsflow.fdi.observers.recall import recall

        model = load_model(os.path.join(MODELS, TRAINED[name].format(axis=axis)))
        u = clipped if COMMAND_INPUT.get(name) == "clipped" else command
        x = inputs.exo(model.exo_input, u, speed, temps)
        return torque - recall(model, x, exo0=model.u0)
    if name == "linear":
        import control
        from scipy.signal import lfilter

        from acsflow.fdi.observers.linear import averaged

        tf = control.tf(averaged(sample_s))
        num, den = (np.asarray(v[0][0], float) for v in (tf.num, tf.den))
        return torque - lfilter(num, den, inputs.exo("referenced", clipped, speed, temps)[..., 0],
                                axis=-1)
    raise ValueError(f"unknown detector {name!r} (physics, atdnn, atdnn_envelope, linear, "
                     "baseline)")


def residuals(name: str, scenarios, sw, known: bool = True) -> np.ndarray:
    """(B, T) residual of detector ``name`` (physics, atdnn, linear, baseline; a suffix
    ``@env``: the same residual, decided with curves designed on the envelope runs)."""
    name = name.removesuffix("@env")
    if name == "physics":
        return design.residual(scenarios, sw, physics_model(), known)
    temps = np.array([s.temperature_c for s in scenarios])
    out = np.empty_like(sw["torque_avg.y"])
    for axis in plant.AXES:
        rows = np.array([s.axis == axis for s in scenarios])
        if not rows.any():
            continue
        out[rows] = residual_of(name, axis, sw["command_avg.y"][rows], sw["torque_avg.y"][rows],
                                sw["wheel.speed"][rows], temps[rows], sw.sample_s,
                                sw["clipped_avg.y"][rows])
    return out


@functools.cache
def envelope_curves(name: str, axis: str) -> Thresholds:
    """Curves for a rival redesigned like the physics detector's 20-min rule (design runs,
    seed 1; its ``axis``'s runs; band at least ±RULE_HALF_WIDTH in torque)."""
    sc, sw = design.design_runs()
    rows = np.array([s.axis == axis for s in sc])
    r = residuals(name, sc, sw)[rows]
    half = design.RULE_HALF_WIDTH / (plant.torque_per_volt() if name == "baseline" else 1.0)
    return design.rule_thresholds(r, sw["setpoint.angle"][rows], sw.sample_s, half)


@functools.cache
def envelope_cusum(name: str, axis: str) -> tuple[Thresholds, float]:
    """A rival's CUSUM redesigned like the physics detector's: 1-min curves (band at least
    ±CUSUM_HALF_WIDTH in torque) and h = 2 x its largest statistic on the design runs."""
    sc, sw = design.design_runs()
    rows = np.array([s.axis == axis for s in sc])
    r, sp = residuals(name, sc, sw)[rows], sw["setpoint.angle"][rows]
    half = design.CUSUM_HALF_WIDTH / (plant.torque_per_volt() if name == "baseline" else 1.0)
    th = design.cusum_thresholds(r, sp, sw.sample_s, half)
    return th, design.design_h(r, sp, th)


def thresholds(name: str, axis: str, rule: str = "rule") -> Thresholds:
    """``name``'s curves: the physics detector's (20-min rule or CUSUM), a rival's
    committed ones (atdnn_envelope's: designed on the envelope runs, fdi/studies/
    atdnn_envelope.py), or with ``@env`` a rival's redesigned on the envelope runs."""
    if name.endswith("@env"):
        return envelope_curves(name.removesuffix("@env"), axis)
    if name == "physics":
        return Thresholds.load(os.path.join(
            MODELS, "physics_thresholds.npz" if rule == "rule" else "physics_cusum_thresholds.npz"))
    suffix = {"atdnn": "", "atdnn_envelope": "_envelope", "linear": "_linear",
              "baseline": "_baseline"}[name]
    return Thresholds.load(os.path.join(MODELS, f"{axis}{suffix}_thresholds.npz"))


def decide(name: str, rule: str, scenarios, sw, r: np.ndarray) -> np.ndarray:
    """(B, T) flags of detector ``name`` with ``rule`` ('rule': 20-min persistence,
    'cusum': CusumDecision with CUSUM_PARAMS on the detector's 1-min band)."""
    sp = sw["setpoint.angle"]
    flags = np.zeros(r.shape, bool)
    for axis in plant.AXES:
        rows = np.array([s.axis == axis for s in scenarios])
        if not rows.any():
            continue
        th = thresholds(name, axis, rule)
        if rule == "rule":
            flags[rows] = th.flags(*design.filtered_records(r[rows], sp[rows], th.window,
                                                            sw.sample_s), sw.time_s) > 0.5
        else:
            params = dict(CUSUM_PARAMS)
            if name != "physics":  # a rival's CUSUM, designed the same way (@env only)
                th, params["h"] = envelope_cusum(name.removesuffix("@env"), axis)
            flags[rows] = design.cusum_statistic(r[rows], sp[rows], th, **params,
                                                 sample_s=sw.sample_s)[0]
    return flags


def excursion(name: str, scenarios, sw, r, skip_min: float = 0.0) -> float:
    """Largest |filtered − band centre| / half-width of the 20-min rule's band, from
    ``skip_min`` into each run on."""
    sp = sw["setpoint.angle"]
    since = since_change_records(sp, sw.sample_s)
    worst = 0.0
    for axis in plant.AXES:
        rows = np.array([s.axis == axis for s in scenarios])
        if not rows.any():
            continue
        th = thresholds(name, axis)
        f = moving_average_records(r[rows], th.window)
        up = np.interp(since[rows], th.times_min, th.upper)
        lo = np.interp(since[rows], th.times_min, th.lower)
        ex = np.abs(f - 0.5 * (up + lo)) / (0.5 * (up - lo))
        worst = max(worst, float(ex[:, sw.time_min >= skip_min].max()))
    return worst


# ----- steady-state gain -----
GAIN_SPEEDS = (-60.0, -25.0, -5.0, 5.0, 25.0, 60.0)
GAIN_TEMPS = (0.0, 23.0, 40.0)
GAIN_LOADS = (-1e-4, -5e-5, 5e-5, 1e-4)
"""Sustained loads on the healthy wheel, N·m (the envelope's ±1e-4)."""


def steady_gain(name: str, axis: str = "yaw", samples: int = 2000) -> np.ndarray:
    """Estimate / healthy torque (1 = the wheel's k_t·G_d) for a sustained load held long
    (``samples`` 6-s samples) on a steady wheel, over GAIN_SPEEDS x GAIN_TEMPS x GAIN_LOADS
    (array of that shape). The command is the trim plus load/(k_t·G_d); torque −load."""
    kg = plant.torque_per_volt()
    grid = np.array(np.meshgrid(GAIN_SPEEDS, GAIN_TEMPS, GAIN_LOADS, indexing="ij")).reshape(3, -1)
    w, temp, load = (np.repeat(g[:, None], samples, 1) for g in grid)
    u = plant.friction_trim_v(w, temp) + load / kg
    torque = -load
    r = residual_of(name, axis, u, torque, w, temp[:, 0], 6.0, u)
    estimate = torque - r
    gain = estimate[:, -1] / torque[:, -1]
    return gain.reshape(len(GAIN_SPEEDS), len(GAIN_TEMPS), len(GAIN_LOADS))


def closed_loop_gain(name, scenarios, sw, r, steady_min: float = 30.0,
                     pooled: bool = False) -> np.ndarray:
    """Per run: 1 − Σ r̄·τ̄ / Σ τ̄² over the 25-min averages from ``steady_min`` after each
    change: how much of the sustained load τ̄ (bias, orbital part, dump) the estimate
    carries (1 = all of it, the healthy wheel's law; the residual keeps 1 − gain of it)."""
    since = since_change_records(sw["setpoint.angle"], sw.sample_s)
    tau = moving_average_records(sw["torque_avg.y"], 250)
    res = moving_average_records(r, 250)
    m = since >= steady_min
    if pooled:  # one number over every run
        return np.array(1.0 - float(tau[m] @ res[m]) / float(tau[m] @ tau[m]))
    out = []
    for i in range(len(scenarios)):
        x, y = tau[i, m[i]], res[i, m[i]]
        out.append(1.0 - float(x @ y) / float(x @ x) if x.size else np.nan)
    return np.array(out)


# ----- run sets -----
def unseen(seed: int = 2, n: int = UNSEEN_N):
    env = envelope.load()
    sc = envelope.sample(env, n, seed)
    return sc, envelope_runs.simulate(sc, env.duration_min, label=f"envelope_s{seed}"), \
        np.full(n, np.inf)


def thesis_faults():
    sc = envelope_runs.thesis_fault_scenarios()
    return sc, envelope_runs.simulate(sc, 400.0, label="envelope_thesis_faults",
                                     signals=envelope_runs.FAULT_SIGNALS), \
        np.full(len(sc), 100.0)


def envelope_faults():
    env = envelope.load()
    sc = envelope_runs.envelope_fault_scenarios(env, 54, 3, 1000.0)
    onset = np.array([min(r[0] for k in ("vbus_faults", "current_faults") for r in s.faults[k])
                      for s in sc])
    return sc, envelope_runs.simulate(sc, 1000.0, label="envelope_faults_s3",
                                         signals=envelope_runs.FAULT_SIGNALS), onset


def acting(sw, onset_min: np.ndarray) -> np.ndarray:
    """(B, T) samples at or after the onset where the fault acts on the wheel: the current
    limit binds (|I_m| >= 0.999 i_max) or the EMF block's headroom V_h
    (EMFTorqueLimiting, eq 2.18-2.20) is <= 0 at the faulty bus voltage. A fault that
    never acts is undetectable by any observer of the wheel."""
    from types import SimpleNamespace

    from acsflow.blocks.wheel import EMFTorqueLimiting

    p = SimpleNamespace(**{q.name: q.default for q in EMFTorqueLimiting.params})
    u = SimpleNamespace(speed=sw["wheel.speed"], current=sw["wheel.current"],
                        v_bus=sw["faults.v_bus"])
    v_h = EMFTorqueLimiting.output(0.0, None, u, p)[3]
    on = (np.abs(sw["wheel.current"]) >= 0.999 * sw["faults.i_max"]) | (
        (v_h <= 0.0) & (sw["faults.v_bus"] < 8.0))
    return on & (sw.time_min[None, :] >= np.asarray(onset_min)[:, None])


SUSTAINED_SAMPLES = 10
"""A fault 'acts' in a run when it acts on at least this many samples (1 min) [R]."""


def fault_class(s) -> str:
    v = s.faults["vbus_faults"][0]
    if v[0] < 1e9:
        return f"8->{v[2]:g} V"
    c = s.faults["current_faults"][0]
    at = f" at {abs(s.omega0):g} rad/s" if not s.changes_min and s.omega0 != 25.0 else ""
    return f"1->{c[2]:g} A{at}" if c[0] < 1e9 else "none"


NAMES = ("physics", "atdnn", "atdnn_envelope", "linear", "baseline", "atdnn@env", "linear@env",
         "baseline@env")
"""Every detector the study scores (a CUSUM too for physics, atdnn_envelope and the @env)."""


def _with_cusum(name: str) -> bool:
    return name.endswith("@env") or name == "atdnn_envelope"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="2", help="unseen fault-free seeds, comma-separated")
    ap.add_argument("--detectors", default=",".join(NAMES),
                    help=f"comma-separated, of {', '.join(NAMES)}")
    a = ap.parse_args(argv)
    names = tuple(a.detectors.split(","))
    unknown = [n for n in names if n not in NAMES]
    if unknown:
        ap.error(f"--detectors: unknown {', '.join(unknown)} (choose from {', '.join(NAMES)})")
    print("== steady-state gain (estimate / healthy torque) over speeds x temps x loads ==")
    for name in names:
        if name.startswith("baseline") or "@" in name:
            continue
        g = np.concatenate([steady_gain(name, ax).ravel() for ax in plant.AXES])
        print(f"{name:9s} min {g.min():.4f} max {g.max():.4f} median {np.median(g):.4f}")
    print("== unseen fault-free envelope runs ==")
    for seed in (int(s) for s in a.seeds.split(",")):
        sc, sw, onset = unseen(seed)
        hours = len(sc) * sw.time_min[-1] / 60.0
        for name in names:
            r = residuals(name, sc, sw)
            fa = decide(name, "rule", sc, sw, r).any(1)
            line = (f"seed {seed} {name:9s} {hours:.0f} axis-h: 20-min rule false-alarm runs "
                    f"{fa.sum()}/{len(sc)}, excursion/band {excursion(name, sc, sw, r):.2f} "
                    f"(after 30 min {excursion(name, sc, sw, r, 30.0):.2f})")
            if name in ("physics", "atdnn", "atdnn_envelope", "linear"):
                since = since_change_records(sw["setpoint.angle"], sw.sample_s)
                load = moving_average_records(sw["torque_avg.y"], 250)[since >= 30.0]
                line += (f", load gain pooled {closed_loop_gain(name, sc, sw, r, pooled=True):.3f}"
                         f" (the wheel's 25-min load: {np.sqrt(np.mean(load ** 2)):.1e} N*m rms)")
            if _with_cusum(name):
                line += f"; CUSUM false-alarm runs {decide(name, 'cusum', sc, sw, r).any(1).sum()}"
            if name == "physics":
                fc = decide(name, "cusum", sc, sw, r).any(1)
                _, g = design.cusum_statistic(r, sw["setpoint.angle"], thresholds(
                    name, "yaw", "cusum"), CUSUM_PARAMS["k"], 1e12, cap=1.0)
                t30 = sw.time_min >= 30.0
                ru = residuals(name, sc, sw, known=False)
                fu = decide(name, "rule", sc, sw, ru).any(1)
                line += (f"; CUSUM false-alarm runs {fc.sum()}, largest statistic / h "
                         f"{g.max() / CUSUM_PARAMS['h']:.2f} (after 30 min "
                         f"{g[:, t30].max() / CUSUM_PARAMS['h']:.2f}); T unknown: rule "
                         f"{fu.sum()}, CUSUM {decide(name, 'cusum', sc, sw, ru).any(1).sum()}")
            print(line, flush=True)
    for label, runs in (("thesis conditions", thesis_faults), ("envelope", envelope_faults)):
        sc, sw, onset = runs()
        classes = [fault_class(s) for s in sc]
        on = acting(sw, onset)
        sustained = on.sum(1) >= SUSTAINED_SAMPLES
        acts = np.where(on.any(1), sw.time_min[np.argmax(on, 1)], np.nan)
        print(f"== faults, {label}: detected / runs where the fault acts >= 1 min; delay after "
              "it first acts, min: median / max ==")
        cols = {}
        for name in names:
            r = residuals(name, sc, sw)
            cols[f"{name} rule"] = score(decide(name, "rule", sc, sw, r), sw.time_min, acts)
            if name == "physics" or _with_cusum(name):
                cols[f"{name} cusum"] = score(decide(name, "cusum", sc, sw, r), sw.time_min, acts)
            if name == "physics":
                ru = residuals(name, sc, sw, known=False)
                cols["physics T-unknown rule"] = score(decide(name, "rule", sc, sw, ru),
                                                       sw.time_min, acts)
        early = {k: score(decide(k.split()[0], "cusum" if "cusum" in k else "rule", sc, sw,
                                 residuals(k.split()[0], sc, sw, "unknown" not in k)),
                          sw.time_min, onset).false_before for k in cols}
        print("| class | " + " | ".join(cols) + " | acts < 1 min | acts after onset, max min |")
        for c in dict.fromkeys(classes):
            rows = np.array([k == c for k in classes]) & sustained
            idle = int(sum(k == c for k in classes) - rows.sum())
            cells = []
            for s in cols.values():
                d = s.delay_min[rows]
                hit = np.isfinite(d)
                cells.append(f"{hit.sum()}/{rows.sum()}: {np.median(d[hit]):.1f} / "
                             f"{d[hit].max():.1f}" if hit.any() else f"0/{rows.sum()}")
            lag = acts[rows] - onset[rows]
            print(f"| {c} | " + " | ".join(cells) + f" | {idle} | "
                  + (f"{np.max(lag):.1f}" if rows.any() else "-") + " |")
        print("| false alarms before the onset | "
              + " | ".join(str(int(v.sum())) for v in early.values()) + " | | |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
