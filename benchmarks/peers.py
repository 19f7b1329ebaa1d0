"""The single-axis benchmark loop (benchmarks/single_axis.yaml) in acsflow and in its peers.

Every implementation integrates the same model with classic fixed-step RK4 at dt = 0.01 s
(except the python-control RK45 row, which is scipy's adaptive integrator on purpose):

    e   = r - theta                          r = 5 deg from t = 0
    u   = kd*((z1 + z2)*e + z1*z2*xi - omega) kd = -700, z1 = 0.1, z2 = 0.01 (derivative on rate)
    v   = clip(u, -5, 5)                     V
    tau = -G_d k_t (v - xl)                  wheel -G_d k_t J s/(J s + tau_v) = -G_d k_t (v - lag v)
    d theta = omega,  d omega = tau/I,  d xi = e,  d xl = (v - xl)/tau_s,  tau_s = J/tau_v

Rows:
  acsflow compiled / interpreted : the diagram file through the runtime (load, resolve, simulate)
  hand-written Python / numba    : one fused scalar RK4 loop over the four states
  bdsim                          : elementary blocks (SUM, GAIN, INTEGRATOR, CLIP, LTI_SISO),
                                   run through solve_ivp with a fixed-step RK4 OdeSolver (below)
  PathSim                        : elementary blocks, pathsim.solvers.RK4 at dt
  python-control                 : an interconnection of NonlinearIOSystem / LinearIOSystem parts
                                   through input_output_response on the dt grid, (a) with the same
                                   fixed-step RK4 OdeSolver (solve_ivp_method=FixedRK4) and (b)
                                   with scipy's adaptive RK45 (default tolerances), t_eval = grid

Slow peers run a shorter span; their 600-s and 6000-s times are extrapolated from steps/s
(marked "extrapolated"). Trajectory difference: max |theta - theta_ref| over the span run,
against the hand-written numba loop (the fused reference).

    python benchmarks/peers.py [--quick]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DIAGRAM = os.path.join(HERE, "single_axis.yaml")

# the model (single_axis.yaml)
R = 5.0 * math.pi / 180.0
KD, Z1, Z2 = -700.0, 0.1, 0.01
GDKT = 0.19 * 0.029
TAU_S = 0.0077 / 3.84e-4
INERTIA = 22.0
VLIM = 5.0
DT = 0.01


# ----------------------------------------------------------------------------------------
# hand-written fused loops
def _rhs(th, om, xi, xl):
    e = R - th
    u = KD * ((Z1 + Z2) * e + Z1 * Z2 * xi - om)
    v = min(max(u, -VLIM), VLIM)
    tau = -GDKT * (v - xl)
    return om, tau / INERTIA, e, (v - xl) / TAU_S


def _make_loop(rhs):
    """RK4 over the four states, logging theta and omega every step; ``rhs`` is _rhs or
    its numba-compiled twin, so plain Python and numba run the same loop."""

    def loop(n, dt, out):
        th = om = xi = xl = 0.0
        h2 = 0.5 * dt
        for k in range(n + 1):
            out[k, 0] = th
            out[k, 1] = om
            if k == n:
                break
            a1, b1, c1, d1 = rhs(th, om, xi, xl)
            a2, b2, c2, d2 = rhs(th + h2 * a1, om + h2 * b1, xi + h2 * c1, xl + h2 * d1)
            a3, b3, c3, d3 = rhs(th + h2 * a2, om + h2 * b2, xi + h2 * c2, xl + h2 * d2)
            a4, b4, c4, d4 = rhs(th + dt * a3, om + dt * b3, xi + dt * c3, xl + dt * d3)
            s = dt / 6.0
            th += s * (a1 + 2 * a2 + 2 * a3 + a4)
            om += s * (b1 + 2 * b2 + 2 * b3 + b4)
            xi += s * (c1 + 2 * c2 + 2 * c3 + c4)
            xl += s * (d1 + 2 * d2 + 2 * d3 + d4)
        return out

    return loop


def fused_python(n: int, dt: float = DT):
    """Plain-Python RK4 over the four states; logs theta, omega every step."""
    return _make_loop(_rhs)(n, dt, np.empty((n + 1, 2)))


_NUMBA = None


def numba_loop():
    """The same loop compiled by numba (scalar code); returns the jitted function."""
    global _NUMBA
    if _NUMBA is None:
        import numba

        _NUMBA = numba.njit(cache=False)(_make_loop(numba.njit(inline="always")(_rhs)))
    return _NUMBA


def fused_numba(n: int, dt: float = DT):
    out = np.empty((n + 1, 2))
    return numba_loop()(n, dt, out)


# ----------------------------------------------------------------------------------------
# a fixed-step RK4 for scipy.integrate.solve_ivp (bdsim and python-control integrate there)
def fixed_rk4_class():
    from scipy.integrate import OdeSolver
    from scipy.integrate._ivp.base import DenseOutput

    class _Linear(DenseOutput):
        def __init__(self, t_old, t, y_old, y):
            super().__init__(t_old, t)
            self.y_old, self.dy, self.h = y_old, y - y_old, t - t_old

        def _call_impl(self, t):
            s = (np.asarray(t) - self.t_old) / self.h
            if np.ndim(t) == 0:
                return self.y_old + s * self.dy
            return self.y_old[:, None] + s[None, :] * self.dy[:, None]

    class FixedRK4(OdeSolver):
        """Classic RK4 at a fixed step ``first_step`` on the grid t0 + k*h (other options,
        e.g. max_step, rtol, atol, are accepted and ignored). Dense output is linear: the
        t_eval grid points are the step ends."""

        def __init__(self, fun, t0, y0, t_bound, vectorized=False, first_step=DT, **_ignored):
            super().__init__(fun, t0, y0, t_bound, vectorized, support_complex=False)
            self.h = float(first_step)
            self.t_start = t0
            self.k = 0
            self.y_old = None

        def _step_impl(self):
            t, y, h = self.t, self.y, self.h
            t_new = self.t_start + (self.k + 1) * h
            if t_new > self.t_bound - 1e-9 * h:
                t_new = self.t_bound
            h = t_new - t
            f = self.fun
            k1 = f(t, y)
            k2 = f(t + h / 2, y + h / 2 * k1)
            k3 = f(t + h / 2, y + h / 2 * k2)
            k4 = f(t + h, y + h * k3)
            self.y_old = y
            self.y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            self.t = t_new
            self.k += 1
            return True, None

        def _dense_output_impl(self):
            return _Linear(self.t_old, self.t, self.y_old, self.y)

    return FixedRK4


# ----------------------------------------------------------------------------------------
# acsflow
def acsflow_plan(duration: float, batch_seeds=None):
    from acsflow.fdi.registry import REGISTRY
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram

    scen = [{"seed": s} for s in batch_seeds] if batch_seeds else None
    return resolve(load_diagram(DIAGRAM, REGISTRY, scen, duration))


def acsflow_run(duration: float, backend: str):
    """(theta array, wall time of the run excluding compile/cache load, whole call)."""
    from acsflow.runtime.scheduler import RunOptions, simulate

    plan = acsflow_plan(duration)
    opts = RunOptions(progress=False)
    t0 = time.perf_counter()
    if backend == "compiled":
        from acsflow.runtime.compiled import simulate_compiled

        res = simulate_compiled(plan, (), opts)
    else:
        res = simulate(plan, (), opts)
    whole = time.perf_counter() - t0
    run = res.meta["wall_time_s"] - res.meta.get("compile_time_s", 0.0)
    return res.signals["body.angle"][:, 0], run, whole


# ----------------------------------------------------------------------------------------
# bdsim
def bdsim_run(duration: float):
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return _bdsim_run(duration)


def _bdsim_run(duration: float):
    import bdsim

    sim = bdsim.BDSim(banner=False, toolboxes=False, sysargs=False, animation=False,
                      graphics=False, progress=False, verbose=False)
    bd = sim.blockdiagram()
    ref = bd.CONSTANT(R)
    err = bd.SUM("+-")                 # e = r - theta
    integ = bd.INTEGRATOR(x0=0.0)      # xi = int e
    kp = bd.GAIN(Z1 + Z2)
    ki = bd.GAIN(Z1 * Z2)
    pid = bd.SUM("++-")                # (z1+z2) e + z1 z2 xi - omega
    kd = bd.GAIN(KD)
    clip = bd.CLIP(min=-VLIM, max=VLIM)
    lag = bd.LTI_SISO(1.0, [TAU_S, 1.0])
    hp = bd.SUM("+-")
    wheel = bd.GAIN(-GDKT)
    acc = bd.GAIN(1.0 / INERTIA)
    rate = bd.INTEGRATOR(x0=0.0)
    angle = bd.INTEGRATOR(x0=0.0)
    bd.connect(ref, err[0])
    bd.connect(angle, err[1])
    bd.connect(err, integ, kp)
    bd.connect(kp, pid[0])
    bd.connect(integ, ki)
    bd.connect(ki, pid[1])
    bd.connect(rate, pid[2])
    bd.connect(pid, kd)
    bd.connect(kd, clip)
    bd.connect(clip, lag, hp[0])
    bd.connect(lag, hp[1])
    bd.connect(hp, wheel)
    bd.connect(wheel, acc)
    bd.connect(acc, rate)
    bd.connect(rate, angle)
    bd.compile(verbose=False)
    t0 = time.perf_counter()
    out = sim.run(bd, T=duration, dt=DT, watch=[angle],
                  solver_args={"method": fixed_rk4_class(), "first_step": DT})
    wall = time.perf_counter() - t0
    theta = np.asarray(out.y0 if hasattr(out, "y0") else out.y[:, 0]).reshape(-1)
    return theta, wall


# ----------------------------------------------------------------------------------------
# PathSim
def pathsim_run(duration: float):
    from pathsim import Connection, Simulation
    from pathsim.blocks import Adder, Amplifier, Constant, Function, Integrator, Scope
    from pathsim.solvers import RK4

    ref = Constant(R)
    err = Adder("+-")
    integ = Integrator(0.0)
    kp = Amplifier(Z1 + Z2)
    ki = Amplifier(Z1 * Z2)
    pid = Adder("++-")
    kd = Amplifier(KD)
    clip = Function(lambda u: min(max(u, -VLIM), VLIM))
    hp = Adder("+-")
    lag_err = Adder("+-")            # v - xl
    lag_gain = Amplifier(1.0 / TAU_S)
    lag = Integrator(0.0)            # xl
    wheel = Amplifier(-GDKT)
    acc = Amplifier(1.0 / INERTIA)
    rate = Integrator(0.0)
    angle = Integrator(0.0)
    scope = Scope()
    blocks = [ref, err, integ, kp, ki, pid, kd, clip, hp, lag_err, lag_gain, lag, wheel, acc,
              rate, angle, scope]
    conns = [
        Connection(ref, err[0]), Connection(angle, err[1], scope[0]),
        Connection(err, integ, kp), Connection(kp, pid[0]), Connection(integ, ki),
        Connection(ki, pid[1]), Connection(rate, pid[2]), Connection(pid, kd),
        Connection(kd, clip), Connection(clip, hp[0], lag_err[0]),
        Connection(lag, hp[1], lag_err[1]),
        Connection(lag_err, lag_gain), Connection(lag_gain, lag), Connection(hp, wheel),
        Connection(wheel, acc), Connection(acc, rate), Connection(rate, angle),
    ]
    sim = Simulation(blocks, conns, dt=DT, Solver=RK4, log=False)
    t0 = time.perf_counter()
    sim.run(duration)
    wall = time.perf_counter() - t0
    t, y = scope.read()
    return np.asarray(t), np.asarray(y).reshape(-1), wall


# ----------------------------------------------------------------------------------------
# python-control
def control_system():
    import control as ct

    pid = ct.ss([[0.0]], [[1.0, -1.0, 0.0]],                      # xi' = r - theta
                [[KD * Z1 * Z2]], [[KD * (Z1 + Z2), -KD * (Z1 + Z2), -KD]],
                inputs=["r", "theta", "omega"], outputs=["u"], name="pid")
    clip = ct.nlsys(None, lambda t, x, u, p: np.clip(u, -VLIM, VLIM),
                    inputs=["u"], outputs=["v"], name="clip")
    wheel = ct.tf([-GDKT * TAU_S, 0.0], [TAU_S, 1.0], inputs="v", outputs="tau", name="wheel")
    body = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0 / INERTIA]], np.eye(2), np.zeros((2, 1)),
                 inputs=["tau"], outputs=["theta", "omega"], name="body")
    return ct.interconnect([pid, clip, ct.ss(wheel), body], inputs=["r"],
                           outputs=["theta", "omega"])


def control_run(duration: float, method: str):
    import control as ct

    sys_ = control_system()
    n = int(round(duration / DT))
    T = np.arange(n + 1) * DT
    kwargs = {}
    if method == "rk4":
        kwargs = {"solve_ivp_method": fixed_rk4_class(), "solve_ivp_kwargs": {"first_step": DT}}
    else:
        kwargs = {"solve_ivp_method": "RK45"}
    t0 = time.perf_counter()
    resp = ct.input_output_response(sys_, T, R * np.ones_like(T), 0.0, **kwargs)
    wall = time.perf_counter() - t0
    return resp.outputs[0], wall


# ----------------------------------------------------------------------------------------
def _median(f, repeat):
    walls, last = [], None
    for _ in range(repeat):
        last = f()
        walls.append(last[-1])
    return statistics.median(walls), walls, last


def measure(quick: bool = False, log=print):
    """All rows. Returns dict(rows=[...], notes=[...])."""
    rows, notes = [], []
    repeat = 3 if quick else 5
    long_spans = (60.0,) if quick else (600.0, 6000.0)
    slow_span = 10.0 if quick else 60.0
    interp_span = 10.0 if quick else 60.0

    def steps(span):
        return int(round(span / DT))

    # reference: numba (compile first)
    t0 = time.perf_counter()
    fused_numba(10)
    numba_compile = time.perf_counter() - t0
    refs = {}
    for span in sorted(set(long_spans) | {slow_span, interp_span}):
        refs[span] = fused_numba(steps(span))[:, 0]

    def add(name, span, wall, walls, theta, extrap, extra=""):
        n = steps(span)
        sps = n / wall
        ref = refs[span]
        m = min(len(ref), len(theta))
        diff = float(np.max(np.abs(np.asarray(theta[:m]) - ref[:m]))) if theta is not None else None
        rows.append(dict(name=name, span_s=span, steps=n, wall_s=wall, walls=walls,
                         steps_per_s=sps, ns_per_step=1e9 / sps, max_diff_rad=diff,
                         wall_600=60000 / sps, wall_6000=600000 / sps,
                         extrapolated=extrap, note=extra))
        log(f"  {name:34s} {span:7.0f} s  {wall:9.4f} s  {sps:12.0f} steps/s  diff {diff:.2e}")

    # numba hand-written
    for span in long_spans:
        med, walls, last = _median(lambda s=span: _timed(lambda: fused_numba(steps(s))), repeat)
        add("hand-written numba (scalar)", span, med, walls, last[0][:, 0], False,
            f"compile {numba_compile:.2f} s")
    # plain Python
    for span in long_spans:
        med, walls, last = _median(lambda s=span: _timed(lambda: fused_python(steps(s))),
                                   max(3, repeat - 2))
        add("hand-written plain Python", span, med, walls, last[0][:, 0], False)
    # acsflow compiled
    try:
        _, _, first = acsflow_run(1.0, "compiled")
        compile_note = f"first call {first:.2f} s (compile or cache load)"
        for span in long_spans:
            def once(s=span):
                th, run, whole = acsflow_run(s, "compiled")
                return th, whole, run
            med, walls, last = _median(once, repeat)
            add("acsflow compiled", span, med, walls, last[0], False,
                compile_note + f"; whole call incl. plan load/cache {last[1]:.3f} s")
    except Exception as exc:  # noqa: BLE001
        notes.append(f"acsflow compiled failed: {exc!r}")
    # acsflow interpreted
    try:
        def once_i():
            th, run, whole = acsflow_run(interp_span, "interpreted")
            return th, run
        med, walls, last = _median(once_i, 3)
        add("acsflow interpreted", interp_span, med, walls, last[0], True)
    except Exception as exc:  # noqa: BLE001
        notes.append(f"acsflow interpreted failed: {exc!r}")
    # bdsim
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            med, walls, last = _median(lambda: bdsim_run(slow_span), 3)
        add("bdsim 1.4 (solve_ivp, fixed RK4)", slow_span, med, walls, last[0], True)
    except Exception as exc:  # noqa: BLE001
        notes.append(f"bdsim could not run: {exc!r}")
        log(f"  bdsim failed: {exc!r}")
    # PathSim
    try:
        def once_p():
            t, y, wall = pathsim_run(slow_span)
            # the Scope records at each step; take the samples on the dt grid
            idx = np.rint(t / DT).astype(int)
            theta = np.full(steps(slow_span) + 1, np.nan)
            ok = (idx >= 0) & (idx < len(theta))
            theta[idx[ok]] = y[ok]
            return theta, wall
        med, walls, last = _median(once_p, 3)
        add("PathSim 0.27 (RK4)", slow_span, med, walls, last[0], True)
    except Exception as exc:  # noqa: BLE001
        notes.append(f"PathSim could not run: {exc!r}")
        log(f"  PathSim failed: {exc!r}")
    # python-control
    for method, label in (("rk4", "python-control 0.10 (solve_ivp, fixed RK4)"),
                          ("rk45", "python-control 0.10 (adaptive RK45)")):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                med, walls, last = _median(lambda m=method: control_run(slow_span, m), 3)
            add(label, slow_span, med, walls, last[0], True,
                "t_eval = dt grid, scipy default rtol 1e-3 / atol 1e-6" if method == "rk45"
                else "")
        except Exception as exc:  # noqa: BLE001
            notes.append(f"python-control ({method}) could not run: {exc!r}")
            log(f"  python-control {method} failed: {exc!r}")

    # ratios to hand-written numba at the same span (numba at the longest comparable span
    # for extrapolated rows: per-step cost is what is compared)
    numba_sps = {r["span_s"]: r["steps_per_s"] for r in rows
                 if r["name"].startswith("hand-written numba")}
    best_numba = max(numba_sps.values())
    for r in rows:
        r["vs_numba"] = (numba_sps.get(r["span_s"], best_numba)) / r["steps_per_s"]
    return dict(rows=rows, notes=notes, repeat=repeat, numba_compile_s=numba_compile)


def _timed(f):
    t0 = time.perf_counter()
    out = f()
    return out, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    res = measure(a.quick)
    for n in res["notes"]:
        print("note:", n, file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
