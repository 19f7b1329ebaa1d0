"""``acsflow demo``: the main job, the thesis's F1 case 1 with two detectors on every wheel.

One simulation of diagrams/fdi/demo.yaml: fault pattern F1 (diagrams/patterns/F1.yaml: five
setpoints over 3000 min, nine bus-voltage and current faults on the yaw wheel, the coupled
three-axis ACS) watched, in the loop and on the same telemetry, by

* the thesis's scheme (Figure 3.8): the committed ATDNN observers (models/AXIS.npz), 25-min
  moving average, threshold curves (models/AXIS_thresholds.npz), 20-min persistence;
* the recommended chain (fdi/observers/detectors.RECOMMENDED, detectors/physics_cusum.yaml):
  the physics-informed wheel observer (models/physics.npz) with the CUSUM decision and its
  committed curves (models/physics_cusum_thresholds.npz), designed on the envelope's runs.

Prints each detector's declared faults (axis, kind, time, delay) against the truth, why
they differ, and, last, the recommended chain's result; writes the logged signals (.npz),
a Rerun recording with a blueprint (.rrd: a tab, a column per wheel, a row per quantity)
and a figure (.png). The first run on a machine compiles the diagram (minutes, cached in
~/.cache/acsflow); later runs take about half a minute.
"""

from __future__ import annotations

import os
import time

import numpy as np

DIAGRAM = ("diagrams", "fdi", "demo.yaml")
PATTERN = "F1"
DURATION_MIN = 3000.0
DETECTORS = {"atdnn": ("f1/fdi.", "thesis ATDNN (20-min rule)"),
             "physics_cusum": ("best.", "physics observer + CUSUM (recommended)")}
"""name -> (prefix of its logged outports in demo.yaml, title)."""
PLANT = ("angle", "setpoint", "command_avg", "clipped_avg", "torque_avg", "wheel_speed",
         "wheel_current", "v_bus", "i_max")


def signals() -> tuple[str, ...]:
    """What the demo keeps of diagrams/fdi/demo.yaml's log."""
    from acsflow.fdi.decision.views import signals as detector_signals

    return tuple(f"f1/acs.{s}" for s in PLANT) + tuple(
        s for prefix, _ in DETECTORS.values() for s in detector_signals(prefix))


def summary(pairs, extra, views) -> dict:
    """Declared / acting faults, false alarms and the delays of one detector."""
    delays = [m.delay_min for m in pairs if m.declaration is not None]
    return {"found": len(delays), "faults": len(pairs), "false_alarms": len(extra),
            "median_delay": float(np.median(delays)) if delays else float("nan"),
            "max_delay": max(delays, default=float("nan"))}


def result_line(name: str, s: dict) -> str:
    return (f"{name}: declared {s['found']} of {s['faults']} faults, {s['false_alarms']} "
            f"false alarms, delay median {s['median_delay']:.1f} min (max "
            f"{s['max_delay']:.1f})")


WHY = """Why they differ (same telemetry, same run):
* The ATDNN's steady-state gain for a small sustained input is 0.15-0.41 of the wheel's
  (docs/atdnn.md): while a faulty yaw wheel turns the body, the healthy roll and pitch
  wheels carry that load and the network reads it as a fault; the physics observer's gain
  is k_t*G_d by construction, so the same load leaves no residual (docs/envelope.md).
* The thesis's rule waits for 20 min outside its band; the CUSUM accumulates the residual
  in band half-widths and declares a large fault within minutes, a small one later.
* 8 -> 5 V and 1 -> 0.5/0.6 A leave the wheel the torque it is asked for: no detector sees
  them (the thesis misses them too); nor 8 -> 4 V at 1750 min: the 1 -> 0.3 A fault before
  it left the yaw wheel near 19 rad/s, where 4 V still drives it. "flag already up": a
  fault that starts while the previous one's flag is still raised."""


def main(out: str, duration_min: float = DURATION_MIN) -> int:
    from acsflow.fdi.decision import views as fdi_views
    from acsflow.fdi.decision.scoring import declarations
    from acsflow.fdi.observers.detectors import RECOMMENDED
    from acsflow.fdi.scenarios.sweep import simulate
    from acsflow.fdi.signals import Sweep
    from acsflow.fdi.studies import three_axis
    from acsflow.fdi.vocabulary import match
    from acsflow.fdi_commands.threeaxis import figure, recording, report_lines
    from acsflow.runtime.manifest import REPO
    from acsflow.runtime.results import atomic_write

    started = time.perf_counter()
    os.makedirs(out, exist_ok=True)
    print(f"simulating {PATTERN} case 1 ({duration_min:g} min, nine faults on the yaw wheel) "
          "with two detectors on every wheel in one run: "
          + " and ".join(title for _, title in DETECTORS.values()) + " ...")
    raw = simulate(os.path.join(REPO, *DIAGRAM), [{}], duration_s=60.0 * duration_min,
                   signals=signals(), cache_dir=os.path.join(out, "cache"), label="demo",
                   refresh=True)
    sw = Sweep(raw.time_s, {k.removeprefix("f1/"): v for k, v in raw.signals.items()},
               raw.cases, raw.sample_s)
    decided = {name: fdi_views.views(sw, prefix.removeprefix("f1/"))
               for name, (prefix, _) in DETECTORS.items()}
    faults = [f for f in three_axis.truth(PATTERN, 1) if f.onset_min < duration_min]
    results = {}
    for name, (_, title) in DETECTORS.items():
        pairs, extra = match(declarations(decided[name], 0), faults)
        results[name] = summary(pairs, extra, decided[name])
        print(f"\n## {name}: {title}\n")
        print("\n".join(report_lines(pairs, extra, decided[name], 0)))
        print("\n" + result_line(name, results[name]))
    print("\n" + WHY + "\n")
    arrays = {"time_s": sw.time_s,
              **{k.replace(".", "_"): sw[k][0] for k in sw.signals if k.startswith("acs.")},
              **{f"{name}_{axis}_{what}": getattr(v, what)[0] for name, axes in decided.items()
                 for axis, v in axes.items() for what in ("filtered", "flag")}}
    atomic_write(os.path.join(out, "demo.npz"), lambda fh: np.savez(fh, **arrays))
    rrd, png = os.path.join(out, "demo.rrd"), os.path.join(out, "demo.png")
    prefixes = {name: prefix.removeprefix("f1/") for name, (prefix, _) in DETECTORS.items()}
    recording(sw, rrd, "demo", {"F1_case1": 0}, prefixes,
              {name: title.partition(" (")[0] for name, (_, title) in DETECTORS.items()},
              plant=("wheel",))
    figure(sw, {title: decided[name] for name, (_, title) in DETECTORS.items()}, 0, png,
           f"acsflow demo: {PATTERN} case 1, faults on the yaw wheel; both detectors in "
           "the loop")
    print(f"wrote {out}/demo.npz, {rrd}, {png} in {time.perf_counter() - started:.0f} s")
    print("recommended chain, " + result_line(RECOMMENDED, results[RECOMMENDED]))
    return 0
