"""``acsflow fdi recovery``: the recovery campaign on the 4-wheel pyramid (fdi/studies/
recovery.py), and ``acsflow fdi case FILE.yaml`` for scenario files that name an array."""

from __future__ import annotations

import os


def cmd_recovery(args) -> int:
    from acsflow.fdi.studies import recovery

    text = recovery.report(args.full, args.out, not args.quiet, args.png)
    print(text)
    stem = os.path.join(args.out, "recovery_full" if args.full else "recovery")
    print(f"wrote {stem}.md, .csv, .rrd, {args.png or stem + '.png'}")
    return 0


def cmd_array_scenarios(args, sf) -> int:
    """Every scenario of an array scenario file (``array:``) as one batch: declarations per
    wheel against the truth, pointing, identification; a report and a Rerun recording."""
    from acsflow.fdi.studies import recovery

    sw = recovery.scenario_file_sweep(sf, not args.quiet)
    text = recovery.scenario_report(sf, sw)
    stem = os.path.join(args.out, os.path.splitext(os.path.basename(sf.path))[0])
    os.makedirs(args.out, exist_ok=True)
    with open(stem + ".md", "w") as fh:
        fh.write(text)
    recovery.file_recording(sf, sw, stem + ".rrd")
    print(text)
    print(f"wrote {stem}.md, .rrd")
    return 0


def add_recovery_commands(sub) -> None:
    p = sub.add_parser("recovery", help="recovery campaign: 4-wheel pyramid, every wheel x "
                                        "fault class x profile, recovery on and off")
    p.add_argument("--full", action="store_true",
                   help="the full size (552 runs) instead of the small one (116 runs)")
    p.add_argument("--out", default=os.path.join("out", "fdi"), help="output folder")
    p.add_argument("--png", default=None, help="the plot (default OUT/recovery.png)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_recovery)
