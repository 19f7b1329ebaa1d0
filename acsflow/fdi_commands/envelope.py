"""``acsflow fdi physics-design | envelope-detectors | atdnn-envelope``: the operating-envelope
designs and scores (docs/envelope.md; ``make envelope``, ``make atdnn-envelope``)."""

from __future__ import annotations

from acsflow.errors import CLIError


def cmd_physics_design(args) -> int:
    from acsflow.fdi.studies import physics_detector

    print("\n".join(physics_detector.write_design(args.out)))
    return 0


def cmd_envelope_detectors(args) -> int:
    from acsflow.fdi.studies import envelope_detectors as es

    names = tuple(args.detectors.split(",")) if args.detectors else es.NAMES
    unknown = [n for n in names if n not in es.NAMES]
    if unknown:
        raise CLIError(f"--detectors: unknown {', '.join(unknown)} (choose from "
                       f"{', '.join(es.NAMES)})")
    try:
        seeds = tuple(int(s) for s in args.seeds.split(","))
    except ValueError:
        raise CLIError(f"--seeds: comma-separated integers, got {args.seeds!r}") from None
    for line in es.report(names, seeds):
        print(line, flush=True)
    return 0


def cmd_atdnn_envelope(args) -> int:
    from acsflow.fdi.studies import atdnn_envelope

    print("\n".join(atdnn_envelope.write_curves(args.out)))
    return 0


def add_envelope_commands(sub) -> None:
    from acsflow.fdi.observers.detectors import MODELS_DIR

    p = sub.add_parser("physics-design", help="design the physics detector on the envelope's "
                                              "design runs (models/physics*.npz)")
    p.add_argument("--out", default=MODELS_DIR, help="folder of the model and curve files")
    p.set_defaults(func=cmd_physics_design)
    p = sub.add_parser("envelope-detectors", help="every detector x rule scored over the "
                                                  "operating envelope (docs/envelope.md)")
    p.add_argument("--seeds", default="2", help="unseen fault-free seeds, comma-separated")
    p.add_argument("--detectors", default=None,
                   help="comma-separated (default every one of envelope_detectors.NAMES)")
    p.set_defaults(func=cmd_envelope_detectors)
    p = sub.add_parser("atdnn-envelope", help="the envelope ATDNN's threshold curves "
                                              "(models/AXIS_envelope_thresholds.npz)")
    p.add_argument("--out", default=MODELS_DIR, help="folder of the curve files")
    p.set_defaults(func=cmd_atdnn_envelope)
