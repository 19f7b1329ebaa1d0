"""How well FaultIdentifier names a fault's value: thesis-condition and envelope fault runs.

Every run is diagrams/fdi/identify_axis.yaml (one envelope axis, the physics CUSUM
detector and FaultIdentifier of diagrams/fdi/wheel_fdi.yaml), one permanent fault of
envelope_runs.THESIS_FAULTS (8 -> 0, 0.5, 2, 3, 4 V; 1 -> 0.1, 0.2, 0.3, 0.4 A): the
thesis's conditions (5 deg, 25 rad/s, 23 degC, every axis) with the fault at ONSET_MIN,
and envelope scenarios (setpoint slews, speeds of either sign, temperatures, sustained
torques) with the fault at a random time. The estimate is read AFTER_MIN after the onset
(the fault acting >= 5 min) and at the end of the run; per fault value: the median and 90th
percentile of |estimate - truth| of the true kind among the runs where it is identifiable,
and the fraction "not identifiable" (no estimate of the true kind: the fault did not bind,
or was not declared). ``python -m acsflow.fdi.studies.recovery_identification``.
"""

from __future__ import annotations

import os
import sys
from dataclasses import replace

import numpy as np

from acsflow.fdi.scenarios import envelope, parameters
from acsflow.fdi.scenarios.sweep import simulate
from acsflow.fdi.studies import envelope_runs
from acsflow.runtime.manifest import REPO

DIAGRAM = os.path.join(REPO, "diagrams", "fdi", "identify_axis.yaml")
ONSET_MIN = 20.0
DURATION_MIN = 60.0
AFTER_MIN = 5.0
SIGNALS = ("fdi.flag", "fdi.v_bus", "fdi.v_bus_sigma", "fdi.i_max", "fdi.i_max_sigma",
           "fdi.identifiable", "fdi.kind")


def scenarios(n_envelope: int = 27, seed: int = 5):
    """(label, Scenario, onset_min) of the thesis-condition and envelope fault runs."""
    thesis = [s for s in envelope_runs.thesis_fault_scenarios(ONSET_MIN)]
    env = replace(envelope.load(), duration_min=DURATION_MIN)
    rng = np.random.default_rng(seed)
    out = [("thesis", s, ONSET_MIN) for s in thesis]
    for i, c in enumerate(envelope.sample(env, n_envelope, seed)):
        kind, value = envelope_runs.THESIS_FAULTS[i % len(envelope_runs.THESIS_FAULTS)]
        onset = float(rng.uniform(10.0, 30.0))
        out.append(("envelope", envelope_runs.with_fault(envelope_runs.within(c, DURATION_MIN),
                                                         kind, value, onset), onset))
    return out


def _fault(s) -> tuple[str, float]:
    (f,) = s.faults
    return f.kind, f.value


def run(progress: bool = True):
    cases = scenarios()
    over = [{f"axis.{k}": v for k, v in o.items()} for o in parameters.batch(
        [s for _, s, _ in cases], parameters.one_axis, DURATION_MIN)]
    for o in over:
        for key in ("temperature_c", "vbus_faults", "current_faults"):
            o[key] = o.pop(f"axis.{key}")
    sw = simulate(DIAGRAM, over, DURATION_MIN * 60.0, signals=SIGNALS, label="identification",
                  progress=progress)
    return cases, sw


def errors(cases, sw) -> list[dict]:
    """One row per run and read-out time: the true fault, the estimate of its kind, whether
    it is identifiable, the kind the block named."""
    t_min = np.asarray(sw.time_s) / 60.0
    rows = []
    for b, (label, s, onset) in enumerate(cases):
        kind, value = _fault(s)
        for when, t in (("+5 min", onset + AFTER_MIN), ("end", t_min[-1])):
            k = min(int(np.searchsorted(t_min, t)), t_min.size - 1)
            est_key, sig_key = ("fdi.v_bus", "fdi.v_bus_sigma") if kind == "vbus" else (
                "fdi.i_max", "fdi.i_max_sigma")
            known = bool(sw["fdi.identifiable"][b, k] > 0.5 and sw[sig_key][b, k] > 0.0)
            rows.append({"set": label, "kind": kind, "value": value, "when": when,
                         "identifiable": known, "estimate": float(sw[est_key][b, k]),
                         "sigma": float(sw[sig_key][b, k]), "named": int(sw["fdi.kind"][b, k]),
                         "declared": bool(sw["fdi.flag"][b, k] > 0.5)})
    return rows


def table(rows: list[dict]) -> str:
    lines = ["| runs | fault | read at | identifiable | median / 90 % error | within target "
             "(0.5 V / 0.05 A or 10 %) | within 3 sigma | kind named right |",
             "|---|---|---|---|---|---|---|---|"]
    keys = sorted({(r["set"], r["kind"], r["value"], r["when"]) for r in rows},
                  key=lambda k: (k[0] != "thesis", k[1], k[2], k[3] != "+5 min"))
    for st, kind, value, when in keys:
        group = [r for r in rows if (r["set"], r["kind"], r["value"], r["when"]) ==
                 (st, kind, value, when)]
        known = [r for r in group if r["identifiable"]]
        unit = "V" if kind == "vbus" else "A"
        err = np.array([abs(r["estimate"] - value) for r in known])
        tol = 0.5 if kind == "vbus" else 0.05
        ok = [abs(r["estimate"] - value) <= max(tol, 0.1 * value) for r in known]
        cover = [abs(r["estimate"] - value) <= 3 * r["sigma"] for r in known]
        named = [r["named"] == (1 if kind == "vbus" else 2) for r in known]
        nominal = "8 V" if kind == "vbus" else "1 A"
        stats = f"{np.median(err):.3f} / {np.percentile(err, 90):.3f} {unit}" if known else "-"
        lines.append(f"| {st} | {nominal} -> {value:g} {unit} | {when} | "
                     f"{len(known)}/{len(group)} | {stats} | {sum(ok)}/{len(known)} | "
                     f"{sum(cover)}/{len(known)} | {sum(named)}/{len(known)} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    cases, sw = run(progress=sys.stderr.isatty())
    rows = errors(cases, sw)
    print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
