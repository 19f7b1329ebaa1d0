"""``acsflow demo``: the main job on the embedded defaults.

Simulates the thesis's section 4.1 scenario on the yaw axis (setpoint step, V_bus fault
8 -> 3 V at t = 100 min, diagrams/setpoint.yaml) next to fault-free runs at setpoints
2.5-7.5 deg, builds threshold curves from the fault-free runs, runs the fault decision
(25-min moving average, band, 20-min persistence) and reports the declared fault against
the truth. Writes the results (.npz), a Rerun recording (.rrd) and a figure (.png).
"""

from __future__ import annotations

import os
import time

import numpy as np

DIAGRAM = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                       "diagrams", "setpoint.yaml")
FAULT = (100.0, 3.0)  # onset min, V_bus after the fault (8 -> 3 V)
HEALTHY_SETPOINTS = (2.5, 3.5, 4.5, 5.5, 6.5, 7.5)
SEEDS = (1, 2, 3, 4, 5)
FIT_SEEDS = (1, 2, 3)  # thresholds come from these; seeds 4 and 5 are held out


def scenarios() -> list[dict]:
    """Fault-free runs (setpoints x seeds), then the faulty one (5 deg, seed 7)."""
    never = [[1e9, 1e9, FAULT[1]]]  # a fault row that never starts: same shape as the faulty run
    runs = [{"setpoint_deg": s, "vbus_faults": never, "seed": seed}
            for s in HEALTHY_SETPOINTS for seed in SEEDS]
    runs.append({"setpoint_deg": 5.0, "vbus_faults": [[FAULT[0], 1e9, FAULT[1]]], "seed": 7})
    return runs


def main(out: str, backend: str = "compiled") -> int:
    from acsflow.fdi import baseline
    from acsflow.fdi.registry import REGISTRY
    from acsflow.fdi.signals import axis_signals
    from acsflow.fdi.thresholds import build, search_alphas
    from acsflow.runtime.backends import run
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram
    from acsflow.runtime.scheduler import RunOptions
    from acsflow.runtime.streaming import RerunSink

    os.makedirs(out, exist_ok=True)
    started = time.perf_counter()
    plan = resolve(load_diagram(DIAGRAM, REGISTRY, scenarios()))
    print(f"simulating {plan.diagram.name}: {plan.batch} scenarios x {plan.n_steps} steps "
          f"(dt = {plan.dt:g} s) ...")
    rrd = os.path.join(out, "demo.rrd")
    results = run(plan, (), RunOptions(progress=True), backend)
    results.save(os.path.join(out, "demo.npz"))
    sig = axis_signals(results)
    speed = np.asarray(results.signals["axis/wheel.speed"])[1:].T
    r = baseline.residual(sig.command, speed)
    seeds = np.array([run["seed"] for run in scenarios()])
    fit = np.isin(seeds, FIT_SEEDS)
    held = ~fit & (np.arange(plan.batch) < plan.batch - 1)
    th = build(r[fit], sig.setpoint[fit], window=250)
    th = search_alphas(th, r[fit], sig.setpoint[fit], margin=1.25, floor=5.0)
    decision = th.decide(r, sig.setpoint, sig.time_s / 60.0)
    false_alarms = int(decision.flag[held].any(axis=1).sum())
    declared = decision.first_flag_min()[-1]
    print(f"thresholds: window {th.window} samples, alpha {th.alpha_upper:+.2f} / "
          f"{th.alpha_lower:+.2f} (from {fit.sum()} fault-free runs: no false alarm there, "
          "x1.25, at least the thesis's 5)")
    print(f"truth:    yaw wheel, V_bus 8 -> {FAULT[1]:g} V at t = {FAULT[0]:g} min")
    if np.isnan(declared):
        print("declared: none")
    else:
        onset = decision.onset_min[-1][np.argmax(decision.time_min >= declared)]
        print(f"declared: yaw wheel fault at t = {declared:.1f} min; the residual left its "
              f"band at t = {onset:.1f} min, {onset - FAULT[0]:.1f} min after the onset")
    print(f"false alarms on {held.sum()} held-out fault-free runs: {false_alarms}")
    record(results, sig, r, th, decision, rrd, RerunSink)
    figure = os.path.join(out, "demo.png")
    plot(results, sig, r, th, decision, held, figure)
    print(f"wrote {out}/demo.npz, {rrd}, {figure} in {time.perf_counter() - started:.0f} s")
    return 0


def record(results, sig, residual, th, decision, path: str, sink_type) -> None:
    """The faulty run and the FDI signals as a Rerun recording with a blueprint."""
    import rerun.blueprint as rrb

    from acsflow.fdi.decision import minutes_since_change, moving_average
    from acsflow.runtime.results import Results

    since = minutes_since_change(sig.setpoint, sig.sample_s)[-1]
    last = {k: v[:, -1:] for k, v in results.signals.items()}
    fdi = {
        "fdi/yaw.residual": moving_average(residual, th.window)[-1],
        "fdi/yaw.upper": np.interp(since, th.times_min, th.upper),
        "fdi/yaw.lower": np.interp(since, th.times_min, th.lower),
        "fdi/yaw.flag": decision.flag[-1].astype(float),
    }
    signals = {k: v[1:] for k, v in last.items()}
    signals.update({k: v[:, None] for k, v in fdi.items()})
    faulty = Results(results.time[1:], signals, {}, {})
    views = [
        rrb.TimeSeriesView(origin="/demo/fdi", name="yaw: filtered residual, thresholds, flag"),
        rrb.TimeSeriesView(origin="/demo/axis/body", name="yaw attitude and rate"),
        rrb.TimeSeriesView(origin="/demo/axis/setpoint", name="setpoint"),
        rrb.TimeSeriesView(origin="/demo/axis/wheel", name="wheel speed and current"),
        rrb.TimeSeriesView(origin="/demo/axis/faults", name="V_bus and current limit"),
    ]
    sink = sink_type("demo", path=path, blueprint=rrb.Blueprint(rrb.Vertical(*views)))
    sink.write(faulty, len(faulty.time))
    sink.close(faulty)


def plot(results, sig, residual, th, decision, held, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from acsflow.fdi.decision import minutes_since_change, moving_average
    from acsflow.runtime.results import atomic_write

    t = sig.time_s / 60.0
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    angle = np.degrees(np.asarray(results.signals["axis/body.angle"])[1:, -1])
    ax[0].plot(t, angle, label="attitude")
    ax[0].plot(t, np.degrees(sig.setpoint[-1]), "--", label="setpoint")
    ax[0].set_ylabel("yaw angle (deg)")
    ax[1].plot(t, sig.command[-1], label="faulty")
    ax[1].plot(t, sig.command[0], alpha=0.6, label="fault-free (2.5 deg)")
    ax[1].set_ylabel("command (V)")
    since = minutes_since_change(sig.setpoint, sig.sample_s)[-1]
    filtered = moving_average(residual, th.window)
    ax[2].plot(t, filtered[-1], label="faulty")
    for row in filtered[held]:  # the held-out fault-free runs
        ax[2].plot(t, row, color="grey", alpha=0.3, lw=0.8)
    ax[2].plot(t, np.interp(since, th.times_min, th.upper), "r--", label="thresholds")
    ax[2].plot(t, np.interp(since, th.times_min, th.lower), "r--")
    ax[2].set_ylabel("filtered residual (V)")
    settled = t > 30.0  # the first minutes hold the setpoint-step transient: zoom past it
    span = np.concatenate([filtered[:, settled].ravel(), th.upper[-1:], th.lower[-1:]])
    pad = 0.1 * (span.max() - span.min() + 1e-9)
    ax[2].set_ylim(span.min() - pad, span.max() + pad)
    ax[3].step(t, decision.flag[-1], where="post", label="fault flag")
    ax[3].axvline(FAULT[0], color="k", ls=":", label="fault onset")
    ax[3].set_ylabel("flag")
    ax[3].set_xlabel("time (min)")
    for a in ax:
        a.legend(loc="upper right", fontsize=8)
        a.grid(alpha=0.3)
    fig.suptitle("acsflow demo: yaw wheel, V_bus 8 -> 3 V at t = 100 min (baseline detector)")
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=100))
    plt.close(fig)
