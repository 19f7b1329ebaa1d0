"""``acsflow fdi campaign`` and ``acsflow fdi train-gru``: the Monte Carlo campaign and rivals.

    acsflow fdi train-gru --axis yaw [--iters 800] [--out out/models/yaw_gru.npz]
    acsflow fdi campaign [--n 40] [--seed 1] [--detectors physics_cusum,atdnn,linear,baseline[,gru]]
    acsflow fdi campaign --envelope [--n 100] [--seed 1] [--batch 10] [--png docs/X.png]

Both take ``--executor processes|dask [--dask tcp://HOST:PORT] [--workers N]``: every
simulation of the campaign runs there (runtime/executors.py), with the same results.

``--envelope``: the three-axis campaign over the operating envelope (issue #15,
fdi/studies/envelope_campaign.py): 3000-min scenarios of diagrams/fdi/campaign.yaml, every
detector x rule of fdi/studies/campaign_diagram.CHAINS in the loop beside one plant, batches
cached (an interrupted run resumes); writes out/fdi/envelope_campaign_sSEED.md and the CSVs.

The campaign draws random fault schedules (fdi/scenarios/campaign.py: axis, kind, magnitude, onset,
duration, overlap) over random setpoints, wheel speeds and seeds, simulates every axis of
every scenario as one batched run of diagrams/fdi/axis.yaml per detector, the detector in
the loop (the axes couple only through ~1e-8 N*m gyroscopic terms; the coupled diagram is
checked by ``acsflow fdi isolation``), and scores each detector's in-loop declarations:
detection rate, false alarms per 1000 h, median and 90th-percentile delay, isolation, by
kind and magnitude class.
Detectors (fdi/observers/detectors.SPECS): ``physics``, ``physics_cusum`` (the physics
observer, models/physics.npz, with its committed curves), ``atdnn`` (models/AXIS.npz),
``atdnn_envelope``, ``linear`` (the linear wheel model, fdi/observers/linear.py),
``baseline`` (command minus trim, V), ``gru`` (out/models/AXIS_gru.npz from train-gru).
"""

from __future__ import annotations

import os

from acsflow.errors import CLIError
from acsflow.fdi.observers.detectors import MODELS_DIR, SPEC, Detector, gru_dir, known
from acsflow.fdi.plant import AXES


def cmd_train_gru(args) -> int:
    from acsflow.fdi.observers.gru import train_gru
    from acsflow.fdi.observers.gru_model import save_gru
    from acsflow.fdi.scenarios import datasets

    rec = datasets.records("thesis", args.axis)
    obs = train_gru(rec, seed=args.seed, iters=args.iters, window=200, name=f"{args.axis}_gru")
    out = args.out or os.path.join(gru_dir(), f"{args.axis}_gru.npz")
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    save_gru(obs, out)
    print(f"GRU observer ({obs.hidden} hidden) for {args.axis}: train MSE "
          f"{obs.meta['train_mse']:.3g} (normalised), {obs.meta['seconds']:.0f} s -> {out}")
    return 0


def run_campaign(n: int, seed: int, names: list[str], models_dir: str, progress: bool = True,
                 grid=None, gru_models: str | None = None):
    """{detector: CampaignScore}, the scenarios, and per detector the false alarms on the
    unseen fault-free check runs (fdi/studies/one_axis.py) of each axis; ``grid``: the
    one-axis design and check grid (default the thesis's, one_axis.THESIS); ``gru_models``:
    the GRU rivals' folder (default fdi/observers/detectors.py gru_dir)."""
    from acsflow.fdi.scenarios import campaign
    from acsflow.fdi.studies import one_axis
    from acsflow.fdi.vocabulary import Declaration

    grid = grid or one_axis.THESIS
    scenarios = campaign.draw_scenarios(n, seed)
    duration = max(s.duration_min for s in scenarios)
    declared = {name: [[] for _ in scenarios] for name in names}
    checks = {name: 0 for name in names}
    for axis in AXES:
        cases = [campaign.axis_scenario(s, axis) for s in scenarios]
        for name in names:
            det = Detector.named(name, models_dir, gru_models=gru_models)
            try:
                _, curves = one_axis.detector_curves(det, axis, progress=progress, grid=grid)
            except ValueError as exc:
                raise CLIError(f"{exc} (make models / acsflow fdi train-gru write them)") \
                    from None
            check = one_axis.run(one_axis.check_cases(axis, grid), f"check_{axis}_recall", det,
                                 axis, curves, progress=progress)
            checks[name] += int(one_axis.false_alarms(check).sum())
            sw = one_axis.run(cases, f"campaign_{axis}_{seed}", det, axis, curves,
                           duration_s=60.0 * duration, progress=progress)
            dec = one_axis.decided(sw)
            for b in range(len(scenarios)):
                declared[name][b] += [Declaration(axis, t, o)
                                      for t, o in campaign.events_from_decision(dec, b)]
    scores = {name: campaign.score(scenarios, declared[name]) for name in names}
    return scores, scenarios, checks


def markdown(scores, scenarios, checks, n_check: int) -> str:
    n_faults = sum(len(s.faults) for s in scenarios)
    lines = [f"{len(scenarios)} scenarios of {scenarios[0].duration_min:g} min x 3 axes, "
             f"{n_faults} faults; each detector decided in the loop (diagrams/fdi/axis.yaml).", "",
             "| detector | detection rate | false alarms / 1000 h | median delay (min) "
             "| p90 delay (min) | isolation | false alarms on the check runs |",
             "|---|---|---|---|---|---|---|"]
    for name, s in scores.items():
        lines.append(f"| {name} | {s.detection_rate:.3f} | {s.false_alarms_per_1000h:.2f} | "
                     f"{s.median_delay_min:.1f} | {s.p90_delay_min:.1f} | "
                     f"{s.isolation_accuracy:.3f} | {checks[name]} / {n_check} |")
    kinds = list(next(iter(scores.values())).by_class)
    lines += ["", "Detection rate by kind and magnitude class (faults in the class):", "",
              "| detector | " + " | ".join(f"{k} {m}" for k, m in kinds) + " |",
              "|---|" + "---|" * len(kinds)]
    for name, s in scores.items():
        lines.append(f"| {name} | " + " | ".join(
            f"{s.by_class[c][1]:.2f} ({s.by_class[c][0]})" if s.by_class[c][0] else "-"
            for c in kinds) + " |")
    return "\n".join(lines)


def cmd_envelope_campaign(args) -> int:
    from acsflow.fdi.studies import envelope_campaign

    if args.n < 1 or args.batch < 1:
        raise CLIError("--n and --batch must be at least 1")
    try:
        only = [int(x) for x in args.only.split(",")] if args.only else None
    except ValueError:
        raise CLIError(f"--only {args.only}: give scenario numbers, e.g. 46,79,80") from None
    try:
        text = envelope_campaign.report(args.n, args.seed, args.batch, args.out, args.png,
                                        not args.quiet, args.minutes, args.done_only, only)
    except ValueError as exc:
        raise CLIError(str(exc)) from None
    return _report(args.out, f"envelope_campaign_s{args.seed}.md",
                   f"Envelope campaign (seed {args.seed})", text)


def cmd_campaign(args) -> int:
    from acsflow.fdi.studies import one_axis

    if args.envelope:
        return cmd_envelope_campaign(args)

    names = [x.strip() for x in args.detectors.split(",") if x.strip()]
    unknown = [x for x in names if not known(x)]
    if unknown or not names:
        what = f"unknown detector {unknown[0]!r}" if unknown else "no detector given"
        raise CLIError(f"--detectors: {what} (choose from {', '.join(SPEC)}, or A&B: "
                       "A confirmed by B)")
    scores, scenarios, checks = run_campaign(args.n, args.seed, names, args.models,
                                             not args.quiet, gru_models=args.gru_models)
    text = markdown(scores, scenarios, checks, 3 * len(one_axis.check_cases("yaw")))
    return _report(args.out, f"campaign_{args.seed}.md",
                   f"Monte Carlo campaign (seed {args.seed})", text)


def _report(folder: str, name: str, title: str, text: str) -> int:
    """Print a campaign's markdown and write it to ``folder/name`` under ``# title``."""
    from acsflow.runtime.results import atomic_write

    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, name)
    atomic_write(path, lambda fh: fh.write(f"# {title}\n\n{text}\n".encode()))
    print(text)
    print(f"wrote {path}")
    return 0


def add_campaign_commands(sub) -> None:
    from acsflow.fdi.plant import AXES as PLANT_AXES

    p = sub.add_parser("train-gru", help="train the GRU rival observer for one axis")
    p.add_argument("--axis", choices=tuple(PLANT_AXES), required=True)
    p.add_argument("--iters", type=int, default=800)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", help="model file (default AXIS_gru.npz in $ACSFLOW_GRU_DIR, else "
                                 "~/.cache/acsflow/models)")
    p.set_defaults(func=cmd_train_gru)

    p = sub.add_parser("campaign", help="Monte Carlo campaign: random faults, every detector")
    p.add_argument("--n", type=int, default=40, help="scenarios (each simulated on 3 axes)")
    p.add_argument("--seed", type=int, default=1, help="campaign seed")
    p.add_argument("--detectors", "--detector", default="physics_cusum,atdnn,linear,baseline",
                   help=f"comma-separated: {', '.join(SPEC)}, or A&B (each with its "
                        "default curves: committed for physics, physics_cusum, "
                        "atdnn_envelope, else designed on the one-axis runs)")
    p.add_argument("--models", default=MODELS_DIR,
                   help="folder with the ATDNN models (default: the package's models/)")
    p.add_argument("--gru-models", default=None,
                   help="folder with the GRU rivals (default $ACSFLOW_GRU_DIR, else "
                        "~/.cache/acsflow/models)")
    p.add_argument("--out", default=os.path.join("out", "fdi"), help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--envelope", action="store_true",
                   help="three-axis campaign over the operating envelope, every detector x rule")
    p.add_argument("--batch", type=int, default=10, help="--envelope: scenarios per run")
    p.add_argument("--minutes", type=float, default=None,
                   help="--envelope: record length (default the envelope's 3000 min)")
    p.add_argument("--png", default=None, help="--envelope: the delay / false-alarm plot")
    p.add_argument("--only", default=None,
                   help="--envelope: just these scenarios (numbers 0..n-1, e.g. 46,79,80), "
                        "one batch, scored the same way")
    p.add_argument("--done-only", action="store_true",
                   help="--envelope: score the cached batches only (nothing simulated)")
    from acsflow.executor_options import executor_options, on_executor

    executor_options(p)
    p.set_defaults(func=on_executor(cmd_campaign))

