"""``acsflow linearize DIAGRAM --inputs A.u --outputs B.y [--at T]``: the diagram's
continuous dynamics at an operating point as a python-control StateSpace
(runtime/linearize.py), printed as its poles and per input/output pair the minimal
transfer function's poles, zeros and DC gain; ``--out FILE.npz`` keeps A, B, C, D and the
names."""

from __future__ import annotations

import warnings

import numpy as np

from acsflow.errors import CLIError


def _complex(values) -> str:
    """``-0.1892±0.1738j, -0.002003, 0 (x5)``: conjugate pairs once, repeats counted."""
    v = np.asarray(values, complex)
    tiny = 1e-12 * max(1.0, float(np.max(np.abs(v)))) if v.size else 0.0
    v = np.where(np.abs(v.real) < tiny, 0.0, v.real) + 1j * np.where(np.abs(v.imag) < tiny,
                                                                    0.0, v.imag)
    items = [f"{x.real:.4g}" + (f"±{abs(x.imag):.4g}j" if x.imag else "")
             for x in np.sort_complex(v) if x.imag >= 0]
    items = ["0" if x in ("0", "-0") else x for x in items]
    out = []
    for x in dict.fromkeys(items):
        n = items.count(x)
        out.append(x if n == 1 else f"{x} (x{n})")
    return ", ".join(out) or "none"


def _clean(coefficients) -> np.ndarray:
    """Polynomial coefficients with the round-off ones (below 1e-9 of the largest) zeroed:
    they would put spurious roots near infinity."""
    c = np.array(coefficients, dtype=float)
    c[np.abs(c) < 1e-9 * np.max(np.abs(c))] = 0.0
    return c


def _trailing_zeros(c) -> int:
    return len(c) - len(np.trim_zeros(c, "b"))


def describe(lin) -> str:
    """The lines ``acsflow linearize`` prints for a runtime.linearize.Linear."""
    import control as ct

    sys = lin.sys
    unit = {k.replace(".", ":"): v for k, v in lin.units.items()}
    lines = [f"{sys.name} at t = {lin.at_s:g} s: {sys.nstates} continuous states, "
             f"{sys.ninputs} input(s), {sys.noutputs} output(s)",
             "  states: " + ", ".join(sys.state_labels),
             f"  poles (A): {_complex(np.linalg.eigvals(sys.A))}"]
    if lin.held:
        lines.append("  held at the operating point (no steady state): " + ", ".join(lin.held))
    for j, u in enumerate(sys.input_labels):
        for i, y in enumerate(sys.output_labels):
            with warnings.catch_warnings():  # scipy: zero leading coefficients
                warnings.simplefilter("ignore")
                tf = ct.minreal(ct.ss2tf(sys[i, j]), verbose=False)
                num, den = (np.trim_zeros(_clean(c), "f") for c in (tf.num[0][0], tf.den[0][0]))
            at_zero = min(_trailing_zeros(num), _trailing_zeros(den))  # s/s cancels
            num, den = num[:len(num) - at_zero], den[:len(den) - at_zero]
            dc = num[-1] / den[-1] if den[-1] else np.inf * np.sign(num[-1])
            units = f" [{unit.get(y.split('[')[0]) or 'any'}/{unit.get(u.split('[')[0]) or 'any'}]"
            lines.append(f"  {u} -> {y}: poles {_complex(np.roots(den))}; zeros "
                         f"{_complex(np.roots(num))}; DC gain {float(np.real(dc)):.6g}{units}")
    return "\n".join(lines)


def cmd_linearize(args, load_plan) -> int:
    """``load_plan(args)``: the command line's loader (acsflow/cli.py), handed in by
    :func:`add_parser` so that this module does not import the command line."""
    from acsflow.runtime.linearize import LinearizeError, linear_model
    from acsflow.runtime.results import atomic_write

    args.duration = max(args.at, 0.0) + 1.0  # the run only has to reach the point
    plan = load_plan(args)
    try:
        lin = linear_model(plan, _split(args.inputs), _split(args.outputs), args.at)
    except LinearizeError as exc:
        raise CLIError(f"{args.diagram}: {exc}") from None
    print(describe(lin))
    if args.out:
        s = lin.sys
        atomic_write(args.out, lambda fh: np.savez(
            fh, A=s.A, B=s.B, C=s.C, D=s.D, states=np.array(s.state_labels),
            inputs=np.array(s.input_labels), outputs=np.array(s.output_labels),
            at_s=np.array(lin.at_s)))
        print(f"wrote {args.out}")
    return 0


def _split(values: list[str]) -> list[str]:
    return [v for item in values for v in item.split(",") if v]


def add_parser(sub, load_plan) -> None:
    p = sub.add_parser("linearize", help="the continuous dynamics at an operating point as "
                                         "a python-control StateSpace")
    p.add_argument("diagram")
    p.add_argument("--inputs", nargs="+", required=True, metavar="BLOCK.PORT",
                   help="leaf input ports (error.a) or signals (pid.command)")
    p.add_argument("--outputs", nargs="+", required=True, metavar="BLOCK.PORT",
                   help="leaf output ports or logged signals (body.angle)")
    p.add_argument("--at", type=float, default=0.0, metavar="T",
                   help="operating point: the state the run reaches at T s (default 0)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--blocks", action="append", metavar="FILE.py|MODULE")
    p.add_argument("--out", help="FILE.npz: A, B, C, D and the names")
    p.set_defaults(func=lambda args: cmd_linearize(args, load_plan), batch=None, grid=None)
