"""``acsflow demo``: the main job on the embedded defaults, the thesis's F1 case 1.

Simulates fault pattern F1 (diagrams/patterns/F1.yaml: five setpoints over 3000 min, nine
bus-voltage and current faults on the yaw wheel; the coupled three-axis ACS) and watches
all three wheels with the committed ATDNN observers (models/AXIS.npz) and their threshold
curves (models/AXIS_thresholds.npz, both written by ``make models``), which run inside the
pattern diagram (diagrams/fdi/acs.yaml: trim reference, observer, moving average,
threshold comparator, 20-min decision per wheel, Figure 3.8). Prints every
declared fault (axis, kind, time, delay) against the truth and writes the logged signals
(.npz), a Rerun recording with a blueprint (.rrd) and a figure (.png).

The first run on a machine compiles the three-axis diagram (a few minutes, cached in
~/.cache/acsflow); later runs take about 15 s.
"""

from __future__ import annotations

import os
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PATTERN = "F1"
DURATION_MIN = 3000.0


def main(out: str, duration_min: float = DURATION_MIN) -> int:
    from acsflow.fdi.decision import views as fdi_views
    from acsflow.fdi.decision.scoring import declarations, match
    from acsflow.fdi.scenarios.sweep import simulate
    from acsflow.fdi.studies import three_axis
    from acsflow.fdi_commands.threeaxis import figure, recording, report_lines
    from acsflow.runtime.results import atomic_write

    started = time.perf_counter()
    os.makedirs(out, exist_ok=True)
    print(f"simulating {PATTERN} case 1 ({duration_min:g} min, faults on the yaw wheel) "
          "with three ATDNN observers ...")
    sw = simulate(three_axis.pattern_path(PATTERN), [three_axis.case_overrides(PATTERN, 1)],
                  duration_s=60.0 * duration_min,
                  signals=three_axis.ACS_SIGNALS + three_axis.FDI_SIGNALS,
                  cache_dir=os.path.join(out, "cache"), label="demo", refresh=True)
    views = fdi_views.views(sw)
    faults = [f for f in three_axis.truth(PATTERN, 1) if f["onset_min"] < duration_min]
    pairs, extra = match(declarations(views, 0), faults)
    print("\n".join(report_lines(pairs, extra, views, 0)))
    found = sum(d is not None for _, d in pairs)
    print(f"declared {found} of {len(pairs)} faults, {len(extra)} false alarms (8 -> 5 V, "
          "1 -> 0.5 A and 0.6 A are below what the thesis detects, too)")
    arrays = {"time_s": sw.time_s, **{k.replace(".", "_"): v[0] for k, v in sw.signals.items()},
              **{f"{a}_flag": v.flag[0] for a, v in views.items()},
              **{f"{a}_residual": v.filtered[0] for a, v in views.items()}}
    atomic_write(os.path.join(out, "demo.npz"), lambda fh: np.savez(fh, **arrays))
    rrd, png = os.path.join(out, "demo.rrd"), os.path.join(out, "demo.png")
    recording(sw, rrd, "demo", {"F1_case1": 0})
    figure(sw, views, 0, png, f"acsflow demo: {PATTERN} case 1, faults on the yaw wheel, "
                              "three ATDNN observers")
    print(f"wrote {out}/demo.npz, {rrd}, {png} in {time.perf_counter() - started:.0f} s")
    return 0
