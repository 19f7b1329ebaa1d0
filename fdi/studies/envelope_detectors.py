"""Scoring the detectors over the operating envelope (docs/envelope.md's numbers).

Detectors: the physics observer (fdi/observers/physics.py, models/physics*.npz) with the 20-min rule
or the CUSUM decision, and, for comparison, the committed thesis ATDNN, linear model and
baseline with their committed threshold curves (models/AXIS*_thresholds.npz, designed on
the thesis's narrow data). Run sets (fdi/scenarios/envelope.yaml, fdi/studies/envelope_runs.py):

* ``unseen``: fault-free envelope runs, seeds 2 and up, 24 x 3000 min each (1200
  axis-hours per seed), never used in the design (seed 1);
* ``thesis``: thesis conditions, every axis x the section 4.1 faults at t = 100 min;
* ``faults``: 54 envelope runs of 1000 min, seed 3, one fault each at 200-600 min.

Every residual, filtered residual and flag is the blocks' own: the detector diagrams
(diagrams/fdi/detectors/) and decision diagrams replayed on the runs' logged telemetry
(fdi/studies/replays.py). ``acsflow fdi envelope-detectors`` prints every table
(:func:`report`); :func:`score` is the hook a campaign calls on any decision's flags.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass

import numpy as np

from acsflow.fdi import plant
from acsflow.fdi.decision.thresholds import Thresholds
from acsflow.fdi.observers.detectors import SPEC, Chain
from acsflow.fdi.scenarios import envelope
from acsflow.fdi.studies import envelope_runs, replays
from acsflow.fdi.studies import physics_detector as design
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
``acsflow fdi physics-design``'s)."""


@dataclass(frozen=True)
class DetectionDelays:
    """Per run: first flag after the onset (min, NaN: none), any flag before it."""

    delay_min: np.ndarray
    false_before: np.ndarray


def score(flag: np.ndarray, time_min: np.ndarray, onset_min: np.ndarray) -> DetectionDelays:
    """Delays and false alarms of flags (B, T) at ``time_min`` for faults at ``onset_min``
    (B,; inf for fault-free runs)."""
    onset = np.asarray(onset_min, float)[:, None]
    flag = flag.astype(bool)
    after = flag & (time_min[None, :] >= onset)
    first = np.where(after.any(1), time_min[np.argmax(after, 1)], np.nan)
    return DetectionDelays(first - onset[:, 0], (flag & (time_min[None, :] < onset)).any(1))


# ----- residuals and decisions of every detector -----
def telemetry(sw, rows=slice(None)) -> dict:
    """The detector inputs (B, T) of an envelope sweep's ``rows``."""
    return {"command": sw["command_avg.y"][rows], "clipped": sw["clipped_avg.y"][rows],
            "torque": sw["torque_avg.y"][rows], "speed": sw["wheel.speed"][rows],
            "setpoint": sw["setpoint.angle"][rows]}


def _axes(scenarios):
    """(axis, row mask) of every axis with runs among ``scenarios``."""
    for axis in plant.AXES:
        rows = np.array([s.axes[0].axis == axis for s in scenarios])
        if rows.any():
            yield axis, rows


def outputs(chain: Chain, rule: str, scenarios, sw, known: bool = True) -> dict:
    """Outputs (B, T) of the generator of ``chain`` (physics, atdnn, atdnn_envelope, linear,
    baseline; ``redesigned``: decided with curves designed on the envelope runs) with
    ``rule`` ('rule': its detector file's 20-min decision with :func:`thresholds`;
    'cusum': physics_cusum.yaml for physics, else decision_cusum.yaml on the residual with
    :func:`envelope_cusum`), by replay of each run's telemetry; ``known``: the physics
    detector's temperature telemetered."""
    base = chain.spec.name
    temps = np.array([s.axes[0].temperature_c for s in scenarios])
    out: dict = {}
    for axis, rows in _axes(scenarios):
        tele = telemetry(sw, rows)
        sets = {"temperature_known": known} if base == "physics" else None
        if rule == "cusum" and base == "physics":
            got = replays.detector("physics_cusum", axis, tele, temps[rows], sets=sets)
        elif rule == "cusum":
            th, h = envelope_cusum(base, axis)
            r = replays.detector(base, axis, tele, temps[rows])["residual"]
            got = replays.decision(r, tele["setpoint"], replays.curves_file(th), cusum=True,
                                   sets={"k": CUSUM_PARAMS["k"], "h": h})
            got["residual"] = r
        else:
            th = thresholds(chain, axis, rule)
            got = replays.detector(base, axis, tele, temps[rows],
                                   curves=replays.curves_file(th), sets=sets)
        for key in ("residual", "filtered", "upper", "lower", "flag"):
            out.setdefault(key, np.zeros(sw["torque_avg.y"].shape))[rows] = got[key]
    return out


def residuals(name: str, scenarios, sw, known: bool = True) -> np.ndarray:
    """(B, T) residual of generator ``name`` (a SPECS name)."""
    return outputs(Chain(SPEC[name]), "rule", scenarios, sw, known)["residual"]


@functools.cache
def envelope_curves(name: str, axis: str) -> Thresholds:
    """Curves for a rival redesigned like the physics detector's 20-min rule (design runs,
    seed 1; its ``axis``'s runs; band at least ±RULE_HALF_WIDTH in torque)."""
    sc, sw = design.design_runs()
    rows = np.array([s.axes[0].axis == axis for s in sc])
    r = residuals(name, [sc[i] for i in np.flatnonzero(rows)], sw.select(rows))
    half = design.RULE_HALF_WIDTH / (plant.torque_per_volt() if name == "baseline" else 1.0)
    return design.rule_thresholds(r, sw["setpoint.angle"][rows], sw.sample_s, half)


@functools.cache
def envelope_cusum(name: str, axis: str) -> tuple[Thresholds, float]:
    """A rival's CUSUM redesigned like the physics detector's: 1-min curves (band at least
    ±CUSUM_HALF_WIDTH in torque) and h = 2 x its largest statistic on the design runs."""
    sc, sw = design.design_runs()
    rows = np.array([s.axes[0].axis == axis for s in sc])
    r = residuals(name, [sc[i] for i in np.flatnonzero(rows)], sw.select(rows))
    sp = sw["setpoint.angle"][rows]
    half = design.CUSUM_HALF_WIDTH / (plant.torque_per_volt() if name == "baseline" else 1.0)
    th = design.cusum_thresholds(r, sp, sw.sample_s, half)
    return th, design.design_h(r, sp, th)


def thresholds(chain: Chain, axis: str, rule: str = "rule") -> Thresholds:
    """``chain``'s curves: the physics detector's (20-min rule or CUSUM), a rival's
    committed ones (atdnn_envelope's: designed on the envelope runs, fdi/studies/
    atdnn_envelope.py), or (``redesigned``) a rival's redesigned on the envelope runs."""
    name = chain.spec.name
    if chain.redesigned:
        return envelope_curves(name, axis)
    spec = SPEC["physics_cusum" if name == "physics" and rule == "cusum" else name]
    return Thresholds.load(os.path.join(MODELS, spec.curves.format(axis=axis)))


def decide(chain: Chain, rule: str, scenarios, sw, known: bool = True) -> np.ndarray:
    """(B, T) flags of ``chain``'s generator with ``rule`` (:func:`outputs`)."""
    return outputs(chain, rule, scenarios, sw, known)["flag"] > 0.5


def excursion(out: dict, time_min: np.ndarray, skip_min: float = 0.0) -> float:
    """Largest |filtered − band centre| / half-width of a 20-min rule's outputs ``out``
    (:func:`outputs`), from ``skip_min`` into each run on."""
    f, up, lo = out["filtered"], out["upper"], out["lower"]
    ex = np.abs(f - 0.5 * (up + lo)) / (0.5 * (up - lo))
    return float(ex[:, time_min >= skip_min].max())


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
    tele = {"command": u, "clipped": u, "torque": torque, "speed": w, "setpoint": 0.0 * u}
    r = replays.detector(name, axis, tele, temp[:, 0])["residual"]
    estimate = torque - r
    gain = estimate[:, -1] / torque[:, -1]
    return gain.reshape(len(GAIN_SPEEDS), len(GAIN_TEMPS), len(GAIN_LOADS))


def closed_loop_gain(name, scenarios, sw, r, steady_min: float = 30.0,
                     pooled: bool = False) -> np.ndarray:
    """Per run: 1 − Σ r̄·τ̄ / Σ τ̄² over the 25-min averages from ``steady_min`` after each
    change: how much of the sustained load τ̄ (bias, orbital part, dump) the estimate
    carries (1 = all of it, the healthy wheel's law; the residual keeps 1 − gain of it)."""
    res, since = design.filtered(r, sw["setpoint.angle"], 250)
    tau = design.filtered(sw["torque_avg.y"], sw["setpoint.angle"], 250)[0]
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
    sc = envelope_runs.healthy(envelope.sample(env, n, seed))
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
    onset = np.array([envelope_runs.onset_of(s) for s in sc])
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
    """A one-axis scenario's fault as the tables name it ('8->3 V', '1->0.4 A at 30 rad/s')."""
    if not s.faults:
        return "none"
    f, c = s.faults[0], s.axes[0]
    if f.kind == "vbus":
        return f"8->{f.value:g} V"
    at = f" at {abs(c.omega0):g} rad/s" if not c.changes_min and c.omega0 != 25.0 else ""
    return f"1->{f.value:g} A{at}"


RIVALS = tuple(Chain(SPEC[name], redesigned=env) for name, env in (
    ("physics", False), ("atdnn", False), ("atdnn_envelope", False), ("linear", False),
    ("baseline", False), ("atdnn", True), ("linear", True), ("baseline", True)))
"""Every detector the study scores (a CUSUM too for physics, atdnn_envelope and the
redesigned rivals), by their tables' names (``atdnn@env``: the redesigned ATDNN)."""
NAMES = tuple(c.name for c in RIVALS)


def _with_cusum(chain: Chain) -> bool:
    return chain.redesigned or chain.spec.name == "atdnn_envelope"


def report(names=NAMES, seeds=(2,)):
    """Every table of docs/envelope.md's scores, line by line (``acsflow fdi
    envelope-detectors``): the steady-state gains, the unseen fault-free runs of ``seeds``,
    the thesis-condition and envelope fault runs, for the detectors ``names`` (of NAMES)."""
    chains = [next(c for c in RIVALS if c.name == n) for n in names]
    yield ("== steady-state gain (estimate / healthy torque) over speeds x temps x loads ==")
    for chain in chains:
        name = chain.name
        if chain.spec.name == "baseline" or chain.redesigned:
            continue
        g = np.concatenate([steady_gain(name, ax).ravel() for ax in plant.AXES])
        yield f"{name:9s} min {g.min():.4f} max {g.max():.4f} median {np.median(g):.4f}"
    yield "== unseen fault-free envelope runs =="
    for seed in seeds:
        sc, sw, onset = unseen(seed)
        hours = len(sc) * sw.time_min[-1] / 60.0
        for chain in chains:
            name = chain.name
            rule = outputs(chain, "rule", sc, sw)
            fa = (rule["flag"] > 0.5).any(1)
            line = (f"seed {seed} {name:9s} {hours:.0f} axis-h: 20-min rule false-alarm runs "
                    f"{fa.sum()}/{len(sc)}, excursion/band {excursion(rule, sw.time_min):.2f} "
                    f"(after 30 min {excursion(rule, sw.time_min, 30.0):.2f})")
            if name in ("physics", "atdnn", "atdnn_envelope", "linear"):
                tau, since = design.filtered(sw["torque_avg.y"], sw["setpoint.angle"], 250)
                load = tau[since >= 30.0]
                gain = closed_loop_gain(name, sc, sw, rule["residual"], pooled=True)
                line += (f", load gain pooled {gain:.3f}"
                         f" (the wheel's 25-min load: {np.sqrt(np.mean(load ** 2)):.1e} N*m rms)")
            if _with_cusum(chain):
                line += f"; CUSUM false-alarm runs {decide(chain, 'cusum', sc, sw).any(1).sum()}"
            if name == "physics":
                fc = decide(chain, "cusum", sc, sw).any(1)
                g = design.cusum_outputs(rule["residual"], sw["setpoint.angle"], thresholds(
                    chain, "yaw", "cusum"), CUSUM_PARAMS["k"], 1e12, cap=1.0)["cusum.statistic"]
                t30 = sw.time_min >= 30.0
                fu = decide(chain, "rule", sc, sw, known=False).any(1)
                line += (f"; CUSUM false-alarm runs {fc.sum()}, largest statistic / h "
                         f"{g.max() / CUSUM_PARAMS['h']:.2f} (after 30 min "
                         f"{g[:, t30].max() / CUSUM_PARAMS['h']:.2f}); T unknown: rule "
                         f"{fu.sum()}, CUSUM "
                         f"{decide(chain, 'cusum', sc, sw, known=False).any(1).sum()}")
            yield line
    for label, runs in (("thesis conditions", thesis_faults), ("envelope", envelope_faults)):
        sc, sw, onset = runs()
        classes = [fault_class(s) for s in sc]
        on = acting(sw, onset)
        sustained = on.sum(1) >= SUSTAINED_SAMPLES
        acts = np.where(on.any(1), sw.time_min[np.argmax(on, 1)], np.nan)
        yield (f"== faults, {label}: detected / runs where the fault acts >= 1 min; delay "
               "after it first acts, min: median / max ==")
        flags = {}
        for chain in chains:
            name = chain.name
            flags[f"{name} rule"] = decide(chain, "rule", sc, sw)
            if name == "physics" or _with_cusum(chain):
                flags[f"{name} cusum"] = decide(chain, "cusum", sc, sw)
            if name == "physics":
                flags["physics T-unknown rule"] = decide(chain, "rule", sc, sw, known=False)
        cols = {k: score(f, sw.time_min, acts) for k, f in flags.items()}
        early = {k: score(f, sw.time_min, onset).false_before for k, f in flags.items()}
        yield "| class | " + " | ".join(cols) + " | acts < 1 min | acts after onset, max min |"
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
            yield (f"| {c} | " + " | ".join(cells) + f" | {idle} | "
                   + (f"{np.max(lag):.1f}" if rows.any() else "-") + " |")
        yield ("| false alarms before the onset | "
               + " | ".join(str(int(v.sum())) for v in early.values()) + " | | |")
