"""Design of the physics detector on fault-free envelope runs: its correction, its threshold
curves for the 20-min rule and for the CUSUM decision, and the CUSUM's threshold.

Everything is designed on the design runs (``DESIGN``: seed 1 of fdi/scenarios/envelope.yaml)
only; the studies check it on unseen seeds (fdi/studies/envelope_detectors.py). Residuals,
filtered residuals and CUSUM statistics are the blocks' own: the detector and decision
diagrams replayed on the runs' logged telemetry (fdi/studies/replays.py). ``acsflow fdi
physics-design`` (:func:`write_design`) writes models/physics.npz,
models/physics_thresholds.npz and models/physics_cusum_thresholds.npz and prints the CUSUM
parameters that diagrams/fdi/detectors/physics_cusum.yaml carries.
"""

from __future__ import annotations

import os

import numpy as np

from acsflow.fdi.decision.thresholds import APPROACHES, Thresholds, build, search_alphas
from acsflow.fdi.observers import physics
from acsflow.fdi.scenarios import envelope
from acsflow.fdi.studies import envelope_runs, replays
from acsflow.runtime.manifest import REPO

MODELS = os.path.join(REPO, "models")
DESIGN = (1, 12)
"""(seed, scenarios) of the design runs: 12 x 3000 min = 600 axis-hours, 4 per axis."""
TRANSIENT_MIN = 5.0
"""The correction is fitted on the samples within this long of a setpoint change (min)."""
CUSUM_WINDOW = 10
"""Moving average in front of the CUSUM, samples (1 min) [R]."""
CUSUM_ALPHA = 5.0
"""The CUSUM's band: mean ± 5 s of the 1-min averaged fault-free residual (its unit)."""
RULE_HALF_WIDTH = 1e-4
"""Smallest half-width of the 20-min rule's band, N·m [R]: a fifth of the 8 -> 4 V fault's
residual at 25 rad/s (5e-4 N·m), 10x the largest fault-free steady excursion measured. A
band from a dozen runs' statistics alone (s(τ) of ~1e-7 N·m) flagged unseen runs."""
CUSUM_HALF_WIDTH = 2e-4
"""Smallest half-width of the CUSUM's band on the 1-min average, N·m [R]: the 1-min average
leaves ~4x the 25-min average's spread after unseen slews (1.5e-4 N·m measured at 2.5 min)."""
CUSUM_K = 0.5
CUSUM_MARGIN = 2.0
"""h = margin x the largest statistic on the design runs (and never below 4)."""


def design_runs(env=None):
    env = env or envelope.load()
    seed, n = DESIGN
    scenarios = envelope_runs.healthy(envelope.sample(env, n, seed))
    return scenarios, envelope_runs.simulate(scenarios, env.duration_min,
                                              label=f"envelope_s{seed}")


def records(sw):
    """(command, torque, speed, setpoint) (B, T) of an envelope sweep."""
    return (sw["clipped_avg.y"], sw["torque_avg.y"], sw["wheel.speed"], sw["setpoint.angle"])


def temperatures(scenarios) -> np.ndarray:
    return np.array([s.axes[0].temperature_c for s in scenarios])


def physics_outputs(scenarios, sw, model_file: str, known: bool = True, log=()) -> dict:
    """Outputs (B, T) of diagrams/fdi/detectors/physics.yaml with the correction
    ``model_file`` on every run of ``sw`` (by replay of its telemetry), as the committed
    design read them: the viscous term at the trapezoid of the end speeds (no mean-speed
    record) and no reversal band (``reversal_speed`` 0). Both only shrink a healthy
    residual (the law's set-membership residual, max(|base| − τ_c, 0), is never larger than
    the ramp's |base − τ_c·mean sgn|), so the curves designed here stay conservative."""
    u, tau, w, sp = records(sw)
    tele = {"clipped": u, "torque": tau, "speed": w, "setpoint": sp}
    return replays.detector("physics", "yaw", tele, temperatures(scenarios), model=model_file,
                            sets={"temperature_known": known, "reversal_speed": 0.0}, log=log)


def fit_correction(scenarios, sw) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares c_tau on the law's residual within TRANSIENT_MIN of a change; c_u = 0.

    Measured: fitting the command terms too cut the largest post-step raw residual by a
    third but gave the estimate a response to slow load changes (orbital torque, dump)
    that left 3-6 % of the sustained load in the 25-min residual (load gain 0.94-0.97 on
    unseen runs); without them the gain stays within 1 % of the law's on the runs with a
    sizeable load, and no decision changed."""
    u, tau, _, _ = records(sw)
    out = physics_outputs(scenarios, sw, replays.physics_model_file(np.zeros(2), np.zeros(2)),
                          log=("decision.since_min",))
    f = physics.features(u, tau)
    use = out["decision.since_min"] < TRANSIENT_MIN
    use[:, 0] = False  # the first sample has no interval before it
    c, *_ = np.linalg.lstsq(f[use][:, :2], out["residual"][use], rcond=None)
    return c, np.zeros(2)


def residual(scenarios, sw, model: dict, known: bool = True) -> np.ndarray:
    model_file = replays.physics_model_file(model["c_tau"], model["c_u"])
    return physics_outputs(scenarios, sw, model_file, known)["residual"]


def filtered(r, sp, window: int):
    """(filtered, since_min) (B, T): decision.yaml's MovingAverage over ``window`` samples
    and ThresholdComparator's clock, replayed on raw residual and setpoint records."""
    out = replays.decision(r, sp, replays.window_curves(window))
    return out["filtered"], out["since_min"]


def rule_thresholds(r, sp, sample_s=6.0, half_width=RULE_HALF_WIDTH) -> Thresholds:
    """The thesis's recall approach (25-min average, persistence 20 min); α searched for
    no flag on the design runs x 1.25, never below 5; the band at least ±half_width (the
    residual's unit: RULE_HALF_WIDTH N·m, over k_t·G_d for a residual in V)."""
    f, since = filtered(r, sp, APPROACHES["recall"][0])
    th = build(f, since, approach="recall", sample_s=sample_s, steady_min=60.0)
    th = search_alphas(th, replays.decision_flags(r, sp), margin=1.25, floor=5.0)
    return floored(th, half_width)


def cusum_thresholds(r, sp, sample_s=6.0, half_width=CUSUM_HALF_WIDTH) -> Thresholds:
    """1-min average, band mean ± CUSUM_ALPHA·s(τ), at least ± CUSUM_HALF_WIDTH."""
    from dataclasses import replace

    f, since = filtered(r, sp, CUSUM_WINDOW)
    th = build(f, since, approach="recall", sample_s=sample_s,
               alpha_upper=CUSUM_ALPHA, alpha_lower=-CUSUM_ALPHA, steady_min=60.0)
    return floored(replace(th, window=CUSUM_WINDOW), half_width)


def floored(th: Thresholds, half_width: float) -> Thresholds:
    """``th`` with its std floor raised so that the band is at least ±half_width (N·m)
    around its mean: std_floor = half_width / min |α|."""
    from dataclasses import replace

    alpha = min(abs(th.alpha_upper), abs(th.alpha_lower))
    return replace(th, std_floor=max(th.std_floor, half_width / alpha))


def cusum_outputs(r, sp, th: Thresholds, k: float, h: float, cap: float = 1.5) -> dict:
    """decision_cusum.yaml's outputs (B, T) on raw residual and setpoint records with the
    curves ``th``, its ``statistic`` (max(g⁺, g⁻), band half-widths) among them."""
    return replays.decision(r, sp, replays.curves_file(th), cusum=True,
                            sets={"k": k, "h": h, "cap": cap}, log=("cusum.statistic",))


def design_h(r, sp, th, k=CUSUM_K, margin=CUSUM_MARGIN) -> float:
    """h = margin x the largest CUSUM statistic on fault-free records (uncapped), >= 4."""
    g = cusum_outputs(r, sp, th, k, 1e12, cap=1.0)["cusum.statistic"]
    return float(max(4.0, margin * g.max()))

def write_design(folder: str = MODELS) -> list[str]:
    """Design the physics detector on the design runs and write models/physics.npz,
    physics_thresholds.npz and physics_cusum_thresholds.npz into ``folder``; what was
    designed, as lines (``acsflow fdi physics-design``)."""
    scenarios, sw = design_runs()
    c_tau, c_u = fit_correction(scenarios, sw)
    model = {"c_tau": c_tau.tolist(), "c_u": c_u.tolist()}
    physics.save_model(os.path.join(folder, "physics.npz"), c_tau, c_u,
                       {"trained_on": f"fdi/scenarios/envelope.yaml seed {DESIGN[0]}, "
                                     f"{DESIGN[1]} runs",
                        "fit": f"least squares, samples < {TRANSIENT_MIN:g} min after a change"})
    r = residual(scenarios, sw, model)
    sp = sw["setpoint.angle"]
    rule = rule_thresholds(r, sp, sw.sample_s)
    rule.save(os.path.join(folder, "physics_thresholds.npz"))
    cus = cusum_thresholds(r, sp, sw.sample_s)
    cus.save(os.path.join(folder, "physics_cusum_thresholds.npz"))
    h = design_h(r, sp, cus)
    return [f"correction c_tau={c_tau.tolist()} c_u={c_u.tolist()}",
            f"20-min rule: alpha {rule.alpha_upper:g}/{rule.alpha_lower:g}, "
            f"floor {rule.std_floor:.3g} N*m",
            f"CUSUM: window {cus.window}, alpha {CUSUM_ALPHA:g}, floor {cus.std_floor:.3g} N*m, "
            f"k {CUSUM_K:g}, h {h:.3g}"]
