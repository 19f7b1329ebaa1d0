"""The ATDNN must-show report: recurrent recall stability, false alarms and detections.

For each trained model (one axis; e.g. trained on the thesis set, the envelope set, and the
envelope set with the wheel-speed input) and the trivial baseline (command minus trim,
fdi/inputs.py):

1. Stability: fault-free runs of diagrams/setpoint.yaml over 3000 min (duration 180000 s,
   a never-starting fault) at setpoints 2.5, 5 and 7.5 deg x initial wheel speeds 20, 25, 30 rad/s,
   batched. Per case: RMS of the raw residual and of its 25-min moving average as fractions
   of the measured torque's standard deviation over the first 200 min (the step response),
   the same over the last 1000 min, and how far two recalls started from the extremes of
   the output range (y0 = out_lo, out_hi) end apart (initial-state sensitivity).
2. Thresholds (fdi/thresholds.py build + search_alphas, margin 1.25, floor alpha 5): designed
   on 200-min fault-free runs of seeds 1 and 2 at the three wheel speeds (23 degC), then
   checked for false alarms on held-out fault-free runs (bearing temperatures 0 and 40 degC
   at 25 rad/s, seed 3; the first 100 min of the fault runs, seed 7; the 3000-min runs,
   seed 5), and for detection of the
   section-1.4 faults at t = 100 min (V_bus 8 -> 2, 3, 4 V; current 1 -> 0.3 A) at every
   setpoint, 200-min runs at 25 rad/s, 23 degC.

Recall is the offline numba recall (fdi/recall.py), the arithmetic of the ATDNNObserver
block, which also serves the speed-input models that the block does not take.

    .venv/bin/python benchmarks/atdnn_recall.py --axis yaw \
        --model thesis=models/yaw_thesis.npz --model envelope=models/yaw.npz \
        --out out/atdnn/validate_yaw.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

from acsflow.fdi import study, sweep

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SETPOINTS = (2.5, 3.5, 4.5, 5.5, 6.5, 7.5)
SPEEDS = (20.0, 25.0, 30.0)
LONG_SETPOINTS = (2.5, 5.0, 7.5)  # the 3000-min runs (9 cases x 18 M steps: the costly part)
LONG_S = 180000.0  # 3000 min
WINDOW = 250  # 25 min of 6-s samples
FAULTS = (("V_bus 8->2 V", "vbus", 2.0), ("V_bus 8->3 V", "vbus", 3.0),
          ("V_bus 8->4 V", "vbus", 4.0), ("current 1->0.3 A", "current", 0.3))
ONSET_MIN = 100.0


def cases_200() -> list[dict]:
    """200-min runs: design (seed 1), held-out fault-free (seed 2, temperatures), faults."""
    out = []
    for seed, role in ((1, "design"), (2, "heldout")):
        for w in SPEEDS:
            for s in SETPOINTS:
                out.append({"role": role, "setpoint": s, "omega0": w, "temp": 23.0,
                            "seed": seed, "fault": None})
    for temp in (0.0, 40.0):
        for s in SETPOINTS:
            out.append({"role": "heldout", "setpoint": s, "omega0": 25.0, "temp": temp,
                        "seed": 3, "fault": None})
    for name, _kind, _v in FAULTS:
        for s in SETPOINTS:
            out.append({"role": "fault", "setpoint": s, "omega0": 25.0, "temp": 23.0,
                        "seed": 7, "fault": name})
    return out


def cases_long() -> list[dict]:
    return [{"role": "long", "setpoint": s, "omega0": w, "temp": 23.0, "seed": 5, "fault": None}
            for s in LONG_SETPOINTS for w in SPEEDS]


def overrides(axis: str, c: dict) -> dict:
    fault = None
    if c["fault"] is not None:
        fault = next((k, v) for n, k, v in FAULTS if n == c["fault"])
    return study.case(axis, c["setpoint"], c["omega0"], c["seed"], fault, ONSET_MIN,
                      temperature_c=c["temp"])


def simulate(axis: str, cases: list[dict], duration: float | None, cache_dir: str) -> dict:
    """Records (B, T) of command, torque, speed, setpoint for ``cases`` (fdi/sweep.py, cached)."""
    sw = sweep.simulate(study.DIAGRAM, [overrides(axis, c) for c in cases], duration,
                        cache_dir=cache_dir, label=f"validate_{axis}")
    return {"command": sw["axis/command_avg.y"], "torque": sw["axis/torque_avg.y"],
            "setpoint": sw["axis/setpoint.angle"], "speed": sw["axis/wheel.speed"],
            "sample_s": np.asarray(sw.sample_s)}


def estimate(model, rec, y0=None):
    """The model's recall on records ``rec`` (the cases' bearing temperatures telemetered)."""
    from acsflow.fdi.inputs import exo
    from acsflow.fdi.recall import recall

    x = exo(model.exo_input, rec["command"], rec["speed"], rec["temp"])
    return recall(model, x, y0=y0, exo0=model.u0)


def rms(x, axis=-1):
    return np.sqrt(np.mean(np.asarray(x) ** 2, axis=axis))


def stability(model, rec, sample_s):
    from acsflow.fdi.decision import moving_average

    est = estimate(model, rec)
    r = rec["torque"] - est
    ma = moving_average(r, WINDOW)
    n200 = int(round(200 * 60 / sample_s))
    late = slice(-int(round(1000 * 60 / sample_s)), None)
    sd = np.std(rec["torque"][:, :n200], axis=1)
    lo = estimate(model, rec, y0=float(model.out_norm.lo[0]))
    hi = estimate(model, rec, y0=float(model.out_norm.hi[0]))
    spread = np.max(np.abs(hi - lo)[:, late], axis=1)
    return {"finite": bool(np.all(np.isfinite(est))),
            "raw_rms": rms(r) / sd, "ma_rms": rms(ma) / sd,
            "late_raw_rms": rms(r[:, late]) / sd, "late_ma_rms": rms(ma[:, late]) / sd,
            "late_est_sd": np.std(est[:, late], axis=1) / sd,
            "y0_spread": spread / sd, "torque_sd": sd}


def detection(residual, rec, cases, sample_s):
    """Thresholds from the design runs; false alarms on held-out runs; fault detections."""
    from acsflow.fdi.thresholds import build, search_alphas

    # design: the fault-free runs of seeds 1 and 2 at the three wheel speeds (one seed alone
    # underestimates the noise band); held out: other seeds and temperatures
    d = np.array([c["fault"] is None and c["seed"] in (1, 2) for c in cases])
    th = build(residual[d], rec["setpoint"][d], window=WINDOW, sample_s=sample_s, steady_min=60.0)
    th = search_alphas(th, residual[d], rec["setpoint"][d], margin=1.25, floor=5.0)
    dec = th.decide(residual, rec["setpoint"])
    flagged = dec.flag.any(axis=1)
    first = dec.first_flag_min(after_min=ONSET_MIN)
    out = {"alpha_upper": th.alpha_upper, "alpha_lower": th.alpha_lower, "heldout": {},
           "faults": {}}
    # separation at t = 190 min (steady state): 25-min mean residual, fault-free range vs faults
    from acsflow.fdi.decision import moving_average

    k = int(round(190 * 60 / sample_s)) - 1
    ma = moving_average(residual, WINDOW)[:, k]
    free = np.array([c["fault"] is None for c in cases])
    hot = np.array([c["fault"] is None and c["temp"] == 23.0 for c in cases])
    out["steady_190"] = {"free_23C": [float(ma[hot].min()), float(ma[hot].max())],
                         "free_all": [float(ma[free].min()), float(ma[free].max())],
                         **{n: float(np.median(ma[[c["fault"] == n for c in cases]]))
                            for n, _k, _v in FAULTS}}
    for b, c in enumerate(cases):
        if c["fault"] is None and not d[b]:
            key = f"{c['temp']:g} degC, 25 rad/s"
            out["heldout"].setdefault(key, []).append(bool(flagged[b]))
    for name, _k, _v in FAULTS:
        rows = [b for b, c in enumerate(cases) if c["fault"] == name]
        early = [bool(dec.flag[b, :int(ONSET_MIN * 60 / sample_s)].any()) for b in rows]
        delays = [float(first[b] - ONSET_MIN) for b in rows]
        onsets = []
        for b in rows:
            if np.isnan(first[b]):
                onsets.append(np.nan)
            else:
                k = int(round(first[b] * 60 / sample_s))
                onsets.append(float(dec.onset_min[b, k] - ONSET_MIN))
        out["faults"][name] = {"delay_min": delays, "excursion_min": onsets,
                               "flag_before_onset": early}
    return out, th


def threshold_checks(residual, rec_long, residual_long, th):
    dec = th.decide(residual_long, rec_long["setpoint"])
    return [bool(f) for f in dec.flag.any(axis=1)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--axis", default="yaw")
    ap.add_argument("--model", action="append", default=[], metavar="NAME=FILE.npz")
    ap.add_argument("--out", default="out/atdnn/validate.json")
    ap.add_argument("--cache-dir", default=os.path.join(ROOT, "out", "data"))
    ap.add_argument("--long-s", type=float, default=LONG_S)
    args = ap.parse_args(argv)

    from acsflow.fdi import inputs
    from acsflow.fdi.model import load_model

    models = {}
    for item in args.model:
        name, _, path = item.partition("=")
        models[name] = load_model(path)
    c200, clong = cases_200(), cases_long()
    rec = simulate(args.axis, c200, None, args.cache_dir)
    long = simulate(args.axis, clong, args.long_s, args.cache_dir)
    rec["temp"] = np.array([c["temp"] for c in c200])
    long["temp"] = np.array([c["temp"] for c in clong])
    sample_s = float(rec["sample_s"])
    report = {"axis": args.axis, "setpoints": SETPOINTS, "speeds": SPEEDS,
              "long_min": args.long_s / 60.0, "models": {}}
    def observer_residual(model):
        return lambda r: r["torque"] - estimate(model, r)

    detectors = {name: observer_residual(m) for name, m in models.items()}
    detectors["baseline"] = lambda r: inputs.exo("referenced", r["command"], r["speed"],
                                                 r["temp"])[..., 0]
    for name, fn in detectors.items():
        entry = {}
        if name in models:
            st = stability(models[name], long, sample_s)
            entry["stability"] = {k: (v.tolist() if isinstance(v, np.ndarray) else v)
                                  for k, v in st.items()}
        det, th = detection(fn(rec), rec, c200, sample_s)
        det["long_false_alarms"] = threshold_checks(None, long, fn(long), th)
        entry["detection"] = det
        report["models"][name] = entry
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(report, fh, indent=1, default=float)
    print(markdown(report, clong))
    return 0


def markdown(report, clong) -> str:
    lines = []
    for name, entry in report["models"].items():
        st = entry.get("stability")
        if st:
            lines += [f"\n#### {name}: recall over {report['long_min']:.0f} min, fault-free",
                      "", "| setpoint (deg) | speed (rad/s) | raw RMS / sd | 25-min MA RMS / sd "
                      "| last 1000 min: raw / MA | y0 spread | stable |",
                      "|---|---|---|---|---|---|---|"]
            for b, c in enumerate(clong):
                ok = st["finite"] and st["y0_spread"][b] < 0.01 and st["late_est_sd"][b] < 0.5
                lines.append(f"| {c['setpoint']:g} | {c['omega0']:g} | {st['raw_rms'][b]:.3f} | "
                             f"{st['ma_rms'][b]:.3f} | {st['late_raw_rms'][b]:.3f} / "
                             f"{st['late_ma_rms'][b]:.3f} | {st['y0_spread'][b]:.1e} | "
                             f"{'yes' if ok else 'NO'} |")
        d = entry["detection"]
        fa = {k: f"{sum(v)}/{len(v)}" for k, v in d["heldout"].items()}
        fa["3000-min runs"] = f"{sum(d['long_false_alarms'])}/{len(d['long_false_alarms'])}"
        lines += [f"\n#### {name}: thresholds alpha {d['alpha_upper']:+.2f} / "
                  f"{d['alpha_lower']:+.2f}; false alarms on held-out fault-free runs: "
                  + ", ".join(f"{k} {v}" for k, v in fa.items()), "",
                  "| fault | detected (of 6 setpoints) | delay to flag (min, median) "
                  "| excursion start after onset (min, median) | flag before onset |",
                  "|---|---|---|---|---|"]
        for fname, f in d["faults"].items():
            dl = np.asarray(f["delay_min"], float)
            ex = np.asarray(f["excursion_min"], float)
            n = int(np.sum(np.isfinite(dl)))
            med = f"{np.nanmedian(dl):.1f}" if n else "-"
            mex = f"{np.nanmedian(ex):.1f}" if n else "-"
            lines.append(f"| {fname} | {n}/6 | {med} | {mex} | {sum(f['flag_before_onset'])} |")
        sep = d["steady_190"]
        lines += ["", "25-min mean residual at t = 190 min: fault-free 23 degC "
                  f"[{sep['free_23C'][0]:.3g}, {sep['free_23C'][1]:.3g}], with 0/40 degC "
                  f"[{sep['free_all'][0]:.3g}, {sep['free_all'][1]:.3g}]; faults (median): "
                  + ", ".join(f"{n} {sep[n]:.3g}" for n, _k, _v in FAULTS)]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
