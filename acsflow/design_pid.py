"""``acsflow design-pid``: the thesis PID (eq 2.36) per axis, checked three ways.

For each axis inertia I (17, 15, 22 kg*m^2, Table 2.3) a small grid over the controller
zeros z_c1, z_c2 and the loop gain K_d/I is searched with python-control for the linear loop
of eq 2.38, G_ol = -G_d k_t J K_d (s+z1)(s+z2) / ((J s + tau_v) I s^2). A design must meet,
in both linear forms,

* overshoot < 20 % and 5 % settling within 30 s (control.step_info), with
  - derivative on error (eq 2.38 as written:  theta/theta_c = G_ol/(1 + G_ol)), and
  - derivative on measurement (what the PID block does; the wheel's +-5 V clip removes the
    derivative kick anyway, reaction_wheel.md 1.7):  theta/theta_c = P C_r/(1 + P F_c),
    C_r = K_d (z1 + z2 + z1 z2/s), P = F_w F_b;
* steady-state error < 0.2 deg under the 5.68e-5 N*m step disturbance (eq 2.41; the K_d
  bound of eq 2.43 is printed too).

The best linear candidates (fastest derivative-on-measurement settling) are then simulated
in the nonlinear loop (diagrams/axis.yaml: the full wheel, +-5 V clip, trimmed start) for
setpoint steps of +2.5, +5, +7.5 and -5 deg in one batched run (step metrics: python-control's
step_info through runtime/results.py); the first that meets the specs there is the axis's
design. Last, the diagram itself is linearised at rest (runtime/linearize.py) and compared
with the design's derivative-on-measurement loop: poles and frequency response.
``--write`` puts the gains into the ``parameters:`` of diagrams/acs.yaml (per axis) and of
axis.yaml, training.yaml, setpoint.yaml (yaw), changing only the numbers.
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import re
import warnings

import numpy as np

from acsflow.blocks.wheel import friction_trim, viscous_coefficient

GD, KT, J = 0.19, 0.029, 0.0077            # Table 2.2
TAU_V = viscous_coefficient(23.0, 1e-2)      # eq 2.21 at 23 degC: 3.84e-4 N*m*s
TAU_C = 0.002
DIS = 5.68e-5                               # eq 2.35 step disturbance, N*m
AXES = {"roll": 17.0, "pitch": 15.0, "yaw": 22.0}
SETPOINTS_DEG = (2.5, 5.0, 7.5, -5.0)
SPEC_OVERSHOOT, SPEC_SETTLING, SPEC_ESS_DEG = 20.0, 30.0, 0.2
DIAGRAMS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "diagrams")

Z1_GRID = (0.1, 0.15, 0.2)
Z2_GRID = (0.001, 0.002, 0.003)
KD_PER_I_GRID = (-30.0, -45.45, -60.0)      # K_d / I, V*s/(rad*kg*m^2); -1000/22 = -45.45


def loops(inertia: float, kd: float, z1: float, z2: float):
    """(derivative-on-error, derivative-on-measurement, disturbance) closed loops."""
    import control as ct

    s = ct.tf("s")
    fw = -GD * KT * J * s / (J * s + TAU_V)
    fb = 1 / (inertia * s**2)
    fc = kd * (s + z1) * (s + z2) / s
    cr = kd * ((z1 + z2) + z1 * z2 / s)
    plant = ct.minreal(fw * fb, verbose=False)
    on_error = ct.feedback(fc * plant, 1)
    on_measurement = ct.minreal(cr * plant / (1 + fc * plant), verbose=False)
    # theta/Z_dis = F_b/(1 + F_c F_w F_b) (eq 2.39), with the wheel's s cancelled by hand
    k = -GD * KT * J * kd
    disturbance = (J * s + TAU_V) / ((J * s + TAU_V) * inertia * s**2
                                     + k * (s + z1) * (s + z2))
    return on_error, on_measurement, disturbance


def linear_figures(inertia, kd, z1, z2) -> dict:
    """Overshoot (%), 5 % settling (s) of both linear forms and e_ss (deg, eq 2.41)."""
    import control as ct

    on_error, on_meas, dist = loops(inertia, kd, z1, z2)
    out = {}
    for name, sys in (("error", on_error), ("measurement", on_meas)):
        if not np.all(np.real(ct.poles(sys)) < 0):
            return {}
        info = ct.step_info(sys, T=np.linspace(0, 200, 4001), SettlingTimeThreshold=0.05)
        out[name] = (info["Overshoot"], info["SettlingTime"])
    out["ess_deg"] = math.degrees(abs(ct.dcgain(dist)) * DIS)
    out["ess_formula_deg"] = math.degrees(TAU_V * DIS / (GD * KT * J * z1 * z2 * abs(kd)))
    out["kd_bound"] = -TAU_V * DIS / (GD * KT * J * z1 * z2 * math.radians(SPEC_ESS_DEG))
    return out


def meets(fig: tuple[float, float]) -> bool:
    return fig[0] < SPEC_OVERSHOOT and fig[1] <= SPEC_SETTLING


def step_figures(t, angle, setpoint) -> tuple[float, float, float]:
    """Overshoot (%), 5 % settling time (s) of a step from 0 to ``setpoint``
    (runtime/results.py step_metrics: python-control's step_info) and the final |error|
    (deg, the largest over the last 30 s)."""
    from acsflow.runtime.results import step_metrics

    info = step_metrics(t, angle, final=setpoint, initial=0.0, settling=0.05)
    tail = t >= t[-1] - 30.0
    return (info["Overshoot"], info["SettlingTime"],
            math.degrees(float(np.max(np.abs(angle[tail] - setpoint)))))


FREQUENCIES_RAD_S = np.logspace(-4, 2, 601)
"""Where the linearised diagram's and the design's frequency responses are compared."""


def linearised_check(inertia, kd, z1, z2, w=FREQUENCIES_RAD_S):
    """diagrams/axis.yaml linearised (runtime/linearize.py: setpoint -> body angle, at rest
    at its setpoint, t = 0) against the design's derivative-on-measurement loop: (the
    diagram's poles (minimal realisation), the design's, the largest relative difference
    of the two frequency responses over ``w`` rad/s). The wheel's 143-Hz torque ripple is
    switched off: linearised at one wheel angle it would be a spurious spring on it."""
    import control as ct

    from acsflow.blocks.registry import REGISTRY
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.linearize import linearize
    from acsflow.runtime.loader import load_diagram

    scen = {"inertia": inertia, "kd": kd, "z1": z1, "z2": z2, "setpoint_deg": 0.0,
            "wheel.ripple_scale": 0.0}
    plan = resolve(load_diagram(os.path.join(DIAGRAMS, "axis.yaml"), REGISTRY, [scen], 1.0))
    sys = linearize(plan, ["error.a"], ["body.angle"])
    design = loops(inertia, kd, z1, z2)[1]
    got = ct.frequency_response(sys, w).complex.ravel()
    want = ct.frequency_response(design, w).complex.ravel()
    with warnings.catch_warnings():  # scipy: the integrators' zero coefficients
        warnings.simplefilter("ignore")
        poles = ct.poles(ct.minreal(ct.ss2tf(sys), verbose=False))
    return (np.sort_complex(poles), np.sort_complex(ct.poles(design)),
            float(np.max(np.abs(got - want) / np.abs(want))))


def nonlinear_figures(designs: list[tuple[float, float, float, float]], duration=120.0,
                      backend="interpreted", dt=0.01):
    """Simulate diagrams/axis.yaml for each (inertia, kd, z1, z2) at the four setpoints.

    One batched run; returns [[(overshoot, settling, e_final), ...per setpoint], ...per design].
    """
    from acsflow.blocks.registry import REGISTRY
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram
    from acsflow.runtime.scheduler import RunOptions, simulate

    scen = [{"inertia": i, "kd": kd, "z1": z1, "z2": z2, "setpoint_deg": sp, "log_s": 0.1,
             "dt": dt, "omega0": 25.0}  # axis.yaml feeds dt to the wheel
            for (i, kd, z1, z2) in designs for sp in SETPOINTS_DEG]
    plan = resolve(load_diagram(os.path.join(DIAGRAMS, "axis.yaml"), REGISTRY,
                                scen, duration))
    run = simulate
    if backend == "compiled":
        from acsflow.runtime.compiled import compiled_support, simulate_compiled

        if not compiled_support(plan):
            run = simulate_compiled
    res = run(plan, (), RunOptions(progress=False))
    t, ang = res.time, res["body.angle"]
    out = []
    for d in range(len(designs)):
        row = []
        for j, sp in enumerate(SETPOINTS_DEG):
            row.append(step_figures(t, ang[:, d * len(SETPOINTS_DEG) + j], math.radians(sp)))
        out.append(row)
    return out


def design_axis(inertia: float, backend="interpreted", top=3, echo=print):
    """Grid search, then nonlinear confirmation of the best ``top`` linear candidates."""
    cands = []
    for z1, z2, kdi in itertools.product(Z1_GRID, Z2_GRID, KD_PER_I_GRID):
        kd = round(kdi * inertia, 2)
        fig = linear_figures(inertia, kd, z1, z2)
        if not fig or not (meets(fig["error"]) and meets(fig["measurement"])):
            continue
        if fig["ess_deg"] >= SPEC_ESS_DEG or kd > fig["kd_bound"]:
            continue
        # rank: derivative-on-measurement settling, then overshoot (the clipped loop's form)
        cands.append((fig["measurement"][1] + 0.2 * fig["measurement"][0], kd, z1, z2, fig))
    cands.sort(key=lambda c: c[0])
    if not cands:
        return None
    chosen = cands[:top]
    nl = nonlinear_figures([(inertia, kd, z1, z2) for _, kd, z1, z2, _ in chosen],
                           backend=backend)
    for (_, kd, z1, z2, fig), rows in zip(chosen, nl, strict=True):
        ok = all(o < SPEC_OVERSHOOT and s <= SPEC_SETTLING and e < SPEC_ESS_DEG
                 for o, s, e in rows)
        if ok:
            return kd, z1, z2, fig, rows
    _, kd, z1, z2, fig = chosen[0]
    return kd, z1, z2, fig, nl[0]


def report(name, inertia, kd, z1, z2, fig, rows, echo=print) -> None:
    echo(f"{name} (I = {inertia:g} kg*m^2): kd = {kd:g} V*s/rad, z1 = {z1:g} 1/s, z2 = {z2:g} 1/s"
         f"   (eq 2.43 bound: kd < {fig['kd_bound']:.1f})")
    echo(f"  linear, derivative on error      : overshoot {fig['error'][0]:5.1f} %, "
         f"settling {fig['error'][1]:5.1f} s, e_ss {fig['ess_deg']:.3f} deg "
         f"(eq 2.41: {fig['ess_formula_deg']:.3f})")
    echo(f"  linear, derivative on measurement: overshoot {fig['measurement'][0]:5.1f} %, "
         f"settling {fig['measurement'][1]:5.1f} s")
    for sp, (o, s, e) in zip(SETPOINTS_DEG, rows, strict=True):
        echo(f"  nonlinear, {sp:+4.1f} deg step      : overshoot {o:5.1f} %, settling {s:5.1f} s, "
             f"final |error| {e:.4f} deg")
    got, want, diff = linearised_check(inertia, kd, z1, z2)
    echo(f"  axis.yaml linearised (acsflow linearize): poles {_poles(got)} (design "
         f"{_poles(want)}); frequency response within {diff:.1e} of the design's")


def _poles(poles) -> str:
    """``-0.1892±0.1738j, -0.002003``: one entry per real pole or conjugate pair."""
    out = [f"{p.real:.4g}{'±' + format(abs(p.imag), '.4g') + 'j' if p.imag else ''}"
           for p in poles if p.imag >= 0]
    return ", ".join(out)


def _number(m: re.Match, value: float) -> str:
    """The matched ``key: number  `` with the new number, padded to keep the comment column."""
    text = repr(value)
    width = len(m.group(2)) + len(m.group(3))
    return m.group(1) + text + " " * max(width - len(text), 1 if m.group(3) else 0)


def write_gains(path: str, gains: dict[str, tuple[float, float, float]]) -> bool:
    """Replace the numbers of ``kd:``/``z1:``/``z2:`` (axis.yaml, yaw) or ``<axis>_kd:`` etc.
    (acs.yaml) lines in the file's ``parameters:``; comments and layout are kept."""
    text = open(path).read()
    new = text
    for axis, values in gains.items():
        for key, value in zip(("kd", "z1", "z2"), values, strict=True):
            for name in (f"{axis}_{key}",) + ((key,) if axis == "yaw" else ()):
                new = re.sub(rf"(?m)^(  {name}:\s*)([-+0-9.eE]+)( *)",
                             lambda m, v=float(value): _number(m, v), new)
    if new != text:
        with open(path, "w") as fh:
            fh.write(new)
    return new != text


def add_parser(sub) -> None:
    p = sub.add_parser("design-pid", help="design the per-axis PID gains (python-control) "
                                          "and check them linear and nonlinear")
    p.add_argument("--axis", choices=tuple(AXES), action="append",
                   help="only this axis (repeatable; default all three)")
    p.add_argument("--write", action="store_true",
                   help="write the gains into the parameters of the diagrams")
    p.add_argument("--backend", choices=("interpreted", "compiled"), default="interpreted",
                   help="backend of the nonlinear check")
    p.set_defaults(func=cmd_design_pid)


def cmd_design_pid(args) -> int:
    print(f"specs: overshoot < {SPEC_OVERSHOOT:g} %, 5 % settling <= {SPEC_SETTLING:g} s, "
          f"e_ss < {SPEC_ESS_DEG:g} deg under {DIS:g} N*m; "
          f"trim {friction_trim(25.0, 23.0, TAU_C, 1e-2, KT, GD):.3f} V at 25 rad/s")
    gains = {}
    for name in args.axis or AXES:
        inertia = AXES[name]
        got = design_axis(inertia, backend=args.backend)
        if got is None:
            print(f"{name}: no grid point meets the linear specs")
            continue
        kd, z1, z2, fig, rows = got
        report(name, inertia, kd, z1, z2, fig, rows)
        gains[name] = (kd, z1, z2)
    if args.write and gains:
        for f in ("axis.yaml", "acs.yaml", "training.yaml", "setpoint.yaml"):
            path = os.path.join(DIAGRAMS, f)
            if os.path.isfile(path):
                print(f"{'updated' if write_gains(path, gains) else 'unchanged'}: {path}")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="acsflow design-pid")
    add_parser(parser.add_subparsers(dest="command", required=True))
    return cmd_design_pid(parser.parse_args(["design-pid", *(argv or [])]))
