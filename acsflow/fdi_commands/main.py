"""``acsflow fdi ...``: train an ATDNN observer on a simulated data set.

    acsflow fdi train --axis yaw --data envelope [--input referenced] [--method adam|thesis]
                      [--restarts 4] [--out models/yaw.npz]

A model recalls inside the diagrams (diagrams/fdi/axis.yaml: ``acsflow run
diagrams/fdi/axis.yaml --set model=M.npz`` logs its residual ``detect.residual``).

The studies register themselves from study.py (thresholds, table, robustness, bank),
threeaxis.py (isolation, case, declared) and campaign.py (campaign, train-gru) beside this
file. Errors are one line with exit code 2 (acsflow.errors.CLIError / ValueError).
"""

from __future__ import annotations

import os

import numpy as np

from acsflow.errors import CLIError

# ----- train -----
STEADY_LOADS = (-1e-4, -5e-5, -2e-5, -1e-5, 0.0, 1e-5, 2e-5, 5e-5, 1e-4)
"""Sustained loads on the healthy wheel [N·m] whose steady torque ``--steady-weight``
holds the network to (the envelope's ±1e-4 N·m, fdi/scenarios/envelope.yaml)."""


def cmd_train(args) -> int:
    from acsflow.fdi import plant
    from acsflow.fdi.observers.detectors import STEADY_LEVELS_V, steady_gain
    from acsflow.fdi.observers.model import save_model
    from acsflow.fdi.observers.train import (
        AdamConfig,
        NetConfig,
        ThesisConfig,
        train,
        wheel_law_points,
    )
    from acsflow.fdi.scenarios import datasets

    out = args.out or os.path.join("models", f"{args.axis}.npz")
    if not out.endswith(".npz"):
        raise CLIError(f"--out {out!r}: the model file must end in .npz")
    if args.restarts < 1:
        raise CLIError("--restarts must be at least 1")
    rec = datasets.records(args.data, args.axis, args.duration, cache_dir=args.data_dir,
                           backend=args.backend)
    seqs = rec.sequences(args.input)
    seeds = [c["seed"] for c in rec.cases]
    held = max(seeds) if len(set(seeds)) > 1 else None
    train_seqs = [s for s, sd in zip(seqs, seeds, strict=True) if sd != held]
    val_seqs = [s for s, sd in zip(seqs, seeds, strict=True) if sd == held] or None
    net = NetConfig(u_lag=args.u_lag, exo_input=args.input)
    if args.method == "thesis":
        config = ThesisConfig(epochs=args.epochs)
        total = args.epochs
    else:
        steady = ()
        if args.steady_weight:
            if args.steady_weight < 0 or args.input != "referenced":
                raise CLIError(f"--steady-weight {args.steady_weight:g}: needs a weight >= 0 "
                             "and --input referenced (the law's input)")
            steady = wheel_law_points(STEADY_LOADS, plant.torque_per_volt())
        config = AdamConfig(iters=args.iters, val_every=min(100, args.iters), steady=steady,
                            steady_weight=args.steady_weight)
        total = args.iters
    description = datasets.describe(args.data, args.axis, args.input, args.duration)
    if held is not None:
        description += f"; validation: the runs of seed {held}"
    print(f"training {args.restarts} x ATDNN 6x3x1 ({args.method}, u(t-{args.u_lag})) on "
          f"{description}: {sum(y.size for _, y in train_seqs)} samples")
    bar, done = _progress(args.restarts * total, args.quiet), {}

    def progress(info):
        step = info["step"]
        bar.update(step - done.get(info["seed"], 0))
        done[info["seed"]] = step
        bar.set_postfix(seed=info["seed"], mse=f"{info['mse']:.3g}")

    try:
        result = train(train_seqs, val=val_seqs, method=args.method, net=net, config=config,
                       restarts=args.restarts, seed=args.seed, n_jobs=args.n_jobs,
                       normalise=True if args.scaling == "minmax" else args.scaling,
                       progress=progress, data_description=description)
    finally:
        bar.close()
    model = result.model
    model.meta["command"] = "acsflow fdi " + " ".join(getattr(args, "fdi_argv", []))
    model.meta["data_set"] = {"name": args.data, "axis": args.axis, "input": args.input,
                              "duration": args.duration}
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    save_model(model, out)
    png = os.path.splitext(out)[0] + ".png"
    plot_curves(result, png, f"ATDNN {args.axis}, {args.data}"
                + f", input {args.input}, {args.method}")
    for r in result.runs:
        print(f"  seed {r.seed}: train MSE {r.train_mse:.3g}, recurrent validation MSE "
              f"{r.val_mse:.3g} ({r.seconds:.0f} s)")
    print(f"chosen: {result.choice} (recurrent validation MSE {result.val_mse:.3g}); "
          f"wrote {out}, {png}")
    gain = steady_gain(model)
    print("steady-state gain (1 = the healthy wheel's k_t*G_d; below it, a sustained load "
          "reads as a fault) at " + ", ".join(f"{1e3 * v:+g}" for v in STEADY_LEVELS_V)
          + " mV above the trim: " + " ".join(f"{g:.2f}" for g in gain))
    return 0


def _progress(total: int, quiet: bool):
    from tqdm import tqdm

    return tqdm(total=total, desc="restarts", unit="it", disable=quiet, leave=False)


def plot_curves(result, path: str, title: str) -> None:
    """Training MSE per iteration (Adam) or epoch (thesis) of every restart, log scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from acsflow.runtime.results import atomic_write

    fig, ax = plt.subplots(figsize=(7, 4))
    for r in result.runs:
        curve = np.asarray(r.curve, float)
        ax.semilogy(np.arange(1, curve.size + 1), np.maximum(curve, 1e-12),
                    label=f"seed {r.seed} (val {r.val_mse:.2g})")
    ax.set_xlabel("epoch" if result.model.meta.get("method") == "thesis" else "iteration")
    ax.set_ylabel("series-parallel MSE (normalised)")
    ax.set_title(title + f"; chosen: {result.choice}")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=90))
    plt.close(fig)


def _keep_argv(func):
    def wrapped(args):
        argv = getattr(args, "argv", [])
        args.fdi_argv = argv[1:] if argv[:1] == ["fdi"] else argv
        return func(args)
    return wrapped


def add_fdi_commands(subparsers) -> None:
    """Register ``fdi`` with its subcommand ``train`` and the studies."""
    from acsflow.fdi.observers.inputs import KINDS
    from acsflow.fdi.plant import AXES
    from acsflow.fdi.scenarios.datasets import SETS

    fdi = subparsers.add_parser("fdi", help="FDI: train observers, run the studies")
    sub = fdi.add_subparsers(dest="fdi_command", required=True)

    p = sub.add_parser("train", help="train an ATDNN observer for one axis")
    p.add_argument("--axis", choices=tuple(AXES), required=True)
    p.add_argument("--data", choices=tuple(SETS), default="envelope",
                   help="thesis: diagrams/training.yaml; envelope: training_envelope.yaml "
                        "over wheel speeds and temperatures")
    p.add_argument("--input", choices=tuple(KINDS), default="command",
                   help="command: u as in the thesis; referenced: u minus the friction trim "
                        "at the sample's mean wheel speed; speed: u and the wheel speed")
    p.add_argument("--method", choices=("adam", "thesis"), default="adam")
    p.add_argument("--restarts", type=int, default=4)
    p.add_argument("--iters", type=int, default=1500, help="Adam iterations per restart")
    p.add_argument("--epochs", type=int, default=20, help="thesis-recipe epochs per restart")
    p.add_argument("--scaling", choices=("minmax", "symmetric"), default="minmax",
                   help="input/target scaling: min-max to [-1, 1] (the thesis models) or "
                        "symmetric +-max|x| (zero stays zero; for the referenced input)")
    p.add_argument("--steady-weight", type=float, default=0.0,
                   help="Adam, input referenced: weight of the healthy wheel's steady law "
                        "(torque = -k_t*G_d * referenced command under sustained loads up to "
                        "+-1e-4 N*m) in the loss (0: off, the thesis models)")
    p.add_argument("--u-lag", type=int, choices=(0, 1), default=0,
                   help="0: the network reads u(t) (reference 2.5); 1: u(t-1) as in the thesis")
    p.add_argument("--seed", type=int, default=0, help="first restart's seed")
    p.add_argument("--n-jobs", type=int, default=2, help="restarts in parallel processes")
    p.add_argument("--duration", type=float, help="override the data set's duration (s)")
    p.add_argument("--data-dir", help="simulated-data cache (default $ACSFLOW_DATA, else "
                                      "~/.cache/acsflow/data)")
    p.add_argument("--backend", choices=("compiled", "interpreted"), default="compiled")
    p.add_argument("--out", help="model file (default models/AXIS.npz); the MSE plot goes "
                                 "next to it as .png")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_keep_argv(cmd_train))

    from acsflow.fdi_commands.study import add_study_commands

    add_study_commands(sub)

    from acsflow.fdi_commands.threeaxis import add_threeaxis_commands

    add_threeaxis_commands(sub)

    from acsflow.fdi_commands.campaign import add_campaign_commands

    add_campaign_commands(sub)

    from acsflow.fdi_commands.recovery import add_recovery_commands

    add_recovery_commands(sub)

    from acsflow.fdi_commands.envelope import add_envelope_commands

    add_envelope_commands(sub)
