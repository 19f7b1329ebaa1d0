"""The envelope campaign (issue #15): random three-axis envelope scenarios with overlapping
faults, every detector x rule of fdi/studies/campaign_diagram.py's SCORED (CHAINS and their
ISOLATED twins through the isolation logic), scored.

Scenarios: fdi/scenarios/envelope_campaign.py. Runs: batches of ``batch`` scenarios of
diagrams/fdi/campaign.yaml (the plant, logging every wheel's 6-s telemetry), each cached
(fdi/scenarios/sweep.py, folder ``$ACSFLOW_DATA/envelope_campaign``), so an interrupted
campaign resumes at the next batch; every chain runs on each wheel's telemetry by replay
of its detector and decision diagrams (fdi/studies/replays.py: the blocks' own outputs,
those of the chain in the loop); each batch is reduced to a small :class:`BatchResult`
(declarations per chain and what each fault did), cached beside it. Scores:
fdi/studies/campaign_table.py.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass

import numpy as np

from acsflow.fdi.observers.detectors import MODELS_DIR
from acsflow.fdi.plant import AXES
from acsflow.fdi.scenarios import envelope
from acsflow.fdi.scenarios import envelope_campaign as ec
from acsflow.fdi.scenarios.sweep import CACHE_DIR, simulate
from acsflow.fdi.studies import campaign_diagram as cd
from acsflow.fdi.studies.attitude import SPEC_DEG, error_deg, minutes_since_change
from acsflow.fdi.vocabulary import Declaration, Scenario

RUN_DIR = os.path.join(CACHE_DIR, "envelope_campaign")
SUSTAINED_SAMPLES = 10
"""A fault 'acts' when it acts on at least this many 6-s samples (1 min) [R] (as
fdi/studies/envelope_detectors.py)."""


@dataclass(frozen=True)
class FaultFate:
    """What one fault did: first sample where it acts on the wheel (min, NaN: never),
    acting samples, largest attitude error on its axis while applied (deg)."""

    acts_min: float
    acting_samples: int
    max_error_deg: float

    @property
    def acts(self) -> bool:
        return self.acting_samples >= SUSTAINED_SAMPLES

    @property
    def compensable(self) -> bool:
        """The axis stayed within attitude.SPEC_DEG while the fault was applied (the
        30 min after a setpoint change excepted)."""
        return self.max_error_deg <= SPEC_DEG


@dataclass(frozen=True)
class BatchResult:
    """Per scenario: ``declared[chain]`` = its Declarations (class or None, torque deficit
    at the declaration [N·m]) by time, ``fates`` one FaultFate per fault."""

    declared: dict
    fates: list

    def to_json(self) -> str:
        return json.dumps({"declared": {k: [[asdict(d) for d in ds] for ds in v]
                                        for k, v in self.declared.items()},
                           "fates": [[asdict(f) for f in fs] for fs in self.fates]})

    @staticmethod
    def from_json(text: str) -> BatchResult:
        d = json.loads(text)
        declared = {k: [[Declaration(**x) for x in ds] for ds in v]
                    for k, v in d["declared"].items()}
        return BatchResult(declared, [[FaultFate(**f) for f in fs] for fs in d["fates"]])


def acting(sw, b: int, axis: int, onset_min: float, removal_min: float) -> np.ndarray:
    """Samples of scenario ``b`` in [onset, removal) where the fault acts on wheel
    ``axis``: the current limit binds or the EMF headroom V_h <= 0 at a faulty bus
    (blocks.wheel.EMFTorqueLimiting's own output)."""
    from types import SimpleNamespace

    from acsflow.blocks.wheel import EMFTorqueLimiting

    p = SimpleNamespace(**{q.name: q.default for q in EMFTorqueLimiting.params})
    speed, current = sw["acs.wheel_speed"][b, :, axis], sw["acs.wheel_current"][b, :, axis]
    v_bus, i_max = sw["acs.v_bus"][b, :, axis], sw["acs.i_max"][b, :, axis]
    v_h = EMFTorqueLimiting.output(0.0, None, SimpleNamespace(
        speed=speed, current=current, v_bus=v_bus), p)[3]
    on = (np.abs(current) >= 0.999 * i_max) | ((v_h <= 0.0) & (v_bus < 8.0))
    t = sw.time_min
    return on & (t >= onset_min) & (t < removal_min)


def fates(sw, b: int, case: Scenario) -> list[FaultFate]:
    """Every fault of ``case`` (scenario ``b`` of the batch ``sw``)."""
    t = sw.time_min
    err = np.abs(error_deg(sw["acs.angle"][b], sw["acs.setpoint"][b]))
    out = []
    for f in case.faults:
        i = AXES.index(f.axis)
        on = acting(sw, b, i, f.onset_min, f.until_min())
        since = minutes_since_change(sw["acs.setpoint"][b, :, i][None], sw.sample_s)[0]
        held = (t >= f.onset_min) & (t < f.until_min()) & (since >= 30.0)
        out.append(FaultFate(float(t[np.argmax(on)]) if on.any() else float("nan"),
                             int(on.sum()), float(err[held, i].max()) if held.any() else 0.0))
    return out


def declarations(out: dict, b: int, scale: float, time_min: np.ndarray,
                 axis: str) -> list[Declaration]:
    """Rising edges of a chain's flag in scenario ``b`` of its outputs ``out`` (B, T) on the
    wheel of ``axis``: the class (views.SEVERITY) or None, the torque deficit at the
    declaration, N·m (``scale``: N·m per residual unit)."""
    from acsflow.blocks.detection import torque_deficit
    from acsflow.fdi.decision.views import SEVERITY

    flag = out["flag"][b] > 0.5
    rows = []
    for k in np.flatnonzero(flag & ~np.concatenate([[False], flag[:-1]])):
        d = torque_deficit(out["filtered"][b, k], out["upper"][b, k], out["lower"][b, k], scale)
        rows.append(Declaration(axis, float(time_min[k]), float(out["onset_min"][b, k]),
                                SEVERITY.get(int(round(out["severity"][b, k]))), float(d)))
    return rows


def chain_outputs(sw, chain: cd.Chain, axis: str, temps: np.ndarray) -> dict:
    """Outputs (B, T) of ``chain`` on ``axis``'s wheel of every scenario of ``sw``, replayed
    on its logged telemetry (fdi/studies/replays.py): the detector file with its trained
    file and curves (``redesigned``: on the envelope runs, envelope_detectors); a CUSUM
    chain whose detector file has the 20-min rule decides the detector's residual with
    decision_cusum.yaml (the curves and h designed like the physics detector's).
    ``temps`` (B,) degC."""
    from acsflow.fdi.studies import envelope_detectors as es
    from acsflow.fdi.studies import replays

    i = AXES.index(axis)
    tele = {dst: sw[f"acs.{src}"][:, :, i] for src, dst in cd.INPUTS}
    spec = chain.spec
    if chain.rule != spec.rules[0]:  # a CUSUM its detector file does not decide with
        th, h = es.envelope_cusum(spec.name, axis)
        r = replays.detector(spec.name, axis, tele, temps)["residual"]
        return replays.decision(r, tele["setpoint"], replays.curves_file(th), cusum=True,
                                sets={"k": es.CUSUM_PARAMS["k"], "h": h})
    curves = replays.curves_file(es.envelope_curves(spec.name, axis)) if chain.redesigned \
        else os.path.join(MODELS_DIR, spec.curves.format(axis=axis))
    return replays.detector(spec.name, axis, tele, temps, curves=curves)


def isolated_outputs(outs: list[dict]) -> list[dict]:
    """A chain's outputs per wheel (AXES order) with each ``flag`` the isolation logic's
    (fdi/studies/replays.py isolation: IsolationMask on the three wheels' flags and
    severities)."""
    from acsflow.fdi.studies import replays

    stack = lambda key: np.stack([o[key] for o in outs], axis=-1)  # noqa: E731
    raised = replays.isolation(stack("flag"), stack("severity"))["flag"]
    return [{**o, "flag": raised[..., i]} for i, o in enumerate(outs)]


def chain_declarations(sw, chain, temps: np.ndarray) -> dict[str, list[list[Declaration]]]:
    """Declarations of ``chain`` per scenario of ``sw``, in time order, and of its
    cd.ISOLATED twin if it has one (by name). ``temps`` (B, 3)."""
    scale = 5.51e-3 if chain.spec.name == "baseline" else 1.0  # the block's
    outs = [chain_outputs(sw, chain, axis, temps[:, i]) for i, axis in enumerate(AXES)]
    named = {chain.name: outs}
    for twin in cd.ISOLATED:
        if twin.chain == chain:
            named[twin.name] = isolated_outputs(outs)
    found = {}
    for name, per_axis in named.items():
        out = [[] for _ in range(temps.shape[0])]
        for axis, got in zip(AXES, per_axis, strict=True):
            for b in range(temps.shape[0]):
                out[b] += declarations(got, b, scale, sw.time_min, axis)
        found[name] = [sorted(d, key=lambda d: d.time_min) for d in out]
    return found


DEEP_RECURSION = 200_000
DEEP_STACK = 512 * 2**20
"""numba's passes recurse about once per basic block of the fused loop: the campaign
diagram's (~180 blocks) exceeds Python's default limit of 1000 ("maximum recursion depth
exceeded", measured), so its compile runs in a thread with this limit and stack [bytes]."""


def deep(fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` in a thread with DEEP_RECURSION and DEEP_STACK."""
    import sys
    import threading

    out: dict = {}

    def target():
        try:
            out["value"] = fn(*args, **kwargs)
        except BaseException as exc:  # noqa: BLE001 - re-raised in the caller
            out["error"] = exc

    old_limit, old_stack = sys.getrecursionlimit(), threading.stack_size()
    sys.setrecursionlimit(DEEP_RECURSION)
    threading.stack_size(DEEP_STACK)
    try:
        t = threading.Thread(target=target)
        t.start()
        t.join()
    finally:
        threading.stack_size(old_stack)
        sys.setrecursionlimit(old_limit)
    if "error" in out:
        raise out["error"]
    return out["value"]


def run_batch(cases: list[Scenario], label: str, progress: bool = True,
              duration_min: float | None = None) -> BatchResult:
    """Simulate (or read from the cache) one batch and reduce it."""
    over = ec.parameters_of(cases)
    duration = duration_min or cases[0].duration_min
    sw = deep(simulate, cd.DIAGRAM, over, 60.0 * duration,
              signals=cd.signals(), cache_dir=RUN_DIR, label=label, progress=progress)
    temps = np.array([[s.temperature_c for s in c.axes] for c in cases])
    declared = {}
    for c in cd.CHAINS:
        declared.update(chain_declarations(sw, c, temps))
    return BatchResult(declared, [fates(sw, b, c) for b, c in enumerate(cases)])


def _batches(cases: list[Scenario], seed: int, batch: int, minutes: float, only=None):
    """(scenarios, tag) of each batch: ``batch`` at a time, or the scenarios numbered
    ``only`` (indices into ``cases``) as one batch; ValueError (one line) for a number
    that is not a scenario of the campaign."""
    if only:
        bad = next((i for i in only if not 0 <= i < len(cases)), None)
        if bad is not None:
            raise ValueError(f"--only: no scenario {bad} among the campaign's "
                             f"{len(cases)} (0-{len(cases) - 1})")
        yield [cases[i] for i in only], \
            f"campaign_s{seed}_only{'-'.join(map(str, only))}_{minutes:g}min"
        return
    for lo in range(0, len(cases), batch):
        part = cases[lo:lo + batch]
        yield part, f"campaign_s{seed}_{lo}-{lo + len(part) - 1}_{minutes:g}min"


def campaign(n: int, seed: int, batch: int = 10, progress: bool = True,
             duration_min: float | None = None, env_path: str | None = None,
             done_only: bool = False, only=None):
    """(cases, BatchResult of all) of ``n`` scenarios in batches of ``batch``; each batch's
    reduction cached as JSON (``RUN_DIR/campaign_s{seed}_{first}-{last}_{minutes}.json``,
    keyed by the scenarios, the diagram, the simulated code, sweep.CODE_FOLDERS, and the
    scored chains). ``done_only``: the cached batches only, nothing simulated (a campaign
    still running). ``only``: just the scenarios of these numbers (0..n-1), one batch,
    simulated and scored the same way (the same scenario's telemetry whatever its batch)."""
    from acsflow.fdi.scenarios.sweep import code_hash

    env = envelope.load(env_path) if env_path else envelope.load()
    if duration_min is not None:
        from dataclasses import replace

        env = replace(env, duration_min=float(duration_min))
    cases = ec.draw(env, n, seed)
    declared = {c.name: [] for c in cd.SCORED}
    all_fates, kept = [], []
    os.makedirs(RUN_DIR, exist_ok=True)
    for part, tag in _batches(cases, seed, batch, env.duration_min, only):
        path = os.path.join(RUN_DIR, tag + ".json")
        key = json.dumps(ec.parameters_of(part), sort_keys=True) + cd.text() + \
            code_hash() + ",".join(c.name for c in cd.SCORED)
        res = None
        if os.path.isfile(path):
            with open(path) as fh:
                saved = json.load(fh)
            if saved.get("key") == key:
                res = BatchResult.from_json(saved["result"])
        if res is None and done_only:
            continue
        if res is None:
            res = run_batch(part, tag, progress, env.duration_min)
            with open(path + ".tmp", "w") as fh:
                json.dump({"key": key, "result": res.to_json()}, fh)
            os.replace(path + ".tmp", path)
        for name in declared:
            declared[name] += res.declared[name]
        all_fates += res.fates
        kept += part
    return kept, BatchResult(declared, all_fates)


def summaries(cases, res: BatchResult, grace_min: float = 60.0):
    """(Summary per chain in SCORED order, every chain's FaultRows)."""
    from acsflow.fdi.studies import campaign_table as ct

    out, rows = [], []
    for c in cd.SCORED:
        r = ct.fault_rows(c.name, cases, res.declared[c.name], res.fates, grace_min)
        out.append(ct.summarise(c.name, cases, res.declared[c.name], r, grace_min))
        rows += r
    return out, rows


def plot(summ, path: str) -> None:
    """Median detection delay (bar: to the 90th percentile) against false alarms per 1000
    axis-hours, one point per detector x rule (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    for s in summ:
        fa = s.score.false_alarms_per_1000h
        rule = next(c.rule for c in cd.SCORED if c.name == s.chain)
        if not np.isfinite(s.median_delay_min):
            continue
        med = max(s.median_delay_min, 0.05)
        ax.errorbar([fa], [med], yerr=[[0.0], [max(s.p90_delay_min - med, 0.0)]],
                    fmt="s" if rule == "cusum" else "o", capsize=3)
        ax.annotate(s.chain, (fa, med), textcoords="offset points", xytext=(5, -10 if
                    "baseline" in s.chain else 4), fontsize=7, rotation=20)
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_yscale("log")
    ax.set_xlabel("false alarms per 1000 fault-free axis-hours (symlog: linear below 1)")
    ax.set_ylabel("delay after the fault acts, min\n(median; bar to the 90th percentile)")
    ax.set_title("Envelope campaign: detector x rule (circles 20-min rule, squares CUSUM)")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def report(n: int, seed: int, batch: int = 10, out: str = os.path.join("out", "fdi"),
           png: str | None = None, progress: bool = True, duration_min: float | None = None,
           done_only: bool = False, only=None) -> str:
    """Run (or resume) the campaign, write the CSVs (fault rows; declarations) under
    ``out`` and the plot ``png``, return the markdown. ``only``: those scenarios (their
    CSV rows numbered 0.. in that order; the header names them)."""
    from acsflow.fdi.studies import campaign_table as ct

    cases, res = campaign(n, seed, batch, progress, duration_min, done_only=done_only,
                          only=only)
    if not cases:
        raise ValueError(f"no batch of campaign seed {seed} is cached yet")
    summ, rows = summaries(cases, res)
    os.makedirs(out, exist_ok=True)
    base = os.path.join(out, f"envelope_campaign_s{seed}")
    ct.write_csv(rows, base + "_faults.csv")
    decl = [Declared(c.name, s, d.axis, d.time_min, d.onset_min, d.magnitude, d.deficit_nm)
            for c in cd.SCORED for s, ds in enumerate(res.declared[c.name]) for d in ds]
    ct.write_csv(decl, base + "_declarations.csv")
    if png:
        plot(summ, png)
    hours = 3 * sum(c.duration_min for c in cases) / 60.0
    n_faults = sum(len(c.faults) for c in cases)
    acting = sum(f.acts for fs in res.fates for f in fs)
    head = (f"{len(cases)} scenarios of {cases[0].duration_min:g} min x 3 axes "
            f"({hours:.0f} axis-hours), {n_faults} faults ({acting} acted >= 1 min, "
            f"{sum(not f.compensable for fs in res.fates for f in fs)} non-compensable), "
            f"campaign seed {seed}"
            + (f", only scenarios {', '.join(map(str, only))} (CSV rows 0-{len(only) - 1})"
               if only else "") + ".\n\n")
    lines = ["", "Severity (true class -> declared class: count, detected faults; best "
             "boundaries on these declarations' torque deficits, N*m):", ""]
    for c in cd.SCORED:
        mine = [r for r in rows if r.chain == c.name]
        m = ct.confusion(mine)
        lo, hi, best = ct.calibrate(mine)
        lines.append(f"- {c.name}: " + ", ".join(f"{a}->{b} {k}" for (a, b), k in
                                                  sorted(m.items()))
                     + f"; best {lo:.2g} / {hi:.2g}: {best:.2f}")
    return head + ct.markdown(summ) + "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Declared:
    """One declaration of a chain (CSV row)."""

    chain: str
    scenario: int
    axis: str
    time_min: float
    onset_min: float
    severity: str | None
    deficit_nm: float
