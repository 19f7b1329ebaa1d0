"""The physics-informed wheel observer: the wheel's torque law plus a trained correction.

The healthy wheel's 6-s averaged reaction torque is, from the rotor (eq 2.8-2.10), the
motor (eq 2.12, 2.17) and the bearing friction (eq 2.21, blocks.wheel.friction_torque):

    τ̂ = −k_t·G_d·ū + τ_v(T)·ω̄ + τ_c·mean(sgn ω) + c·(Δτ, Δū)

with ū the 6-s average of the ±5 V clipped command, ω̄ the interval's mean speed and
mean(sgn ω) the Coulomb sign's mean over a linear speed ramp between them, (|ω_b| −
|ω_a|)/(ω_b − ω_a). ω̄ is the telemetered 6-s mean speed (``mean_speed``: a tachometer
count, the integral of ω over the sample / 6 s, acs.yaml's ``speed_avg``) when
``mean_speed_known``, else the trapezoid of the end samples; the trapezoid misses the mean
of a wheel in a limit cycle (−61 -> +8 -> −61 rad/s every 1.5 min) by up to 4.5 rad/s,
1.7e-3 N·m through τ_v (docs/envelope.md, the isolation errors). Its steady-state gain is
k_t·G_d by construction. The correction is linear in the sample-to-sample differences of the
measured torque (``c_tau``, two lags) and of the command (``c_u``), so it vanishes in steady
state and leaves the gain untouched; it is fitted by least squares on fault-free envelope
runs (fdi/studies/physics_detector.py, models/physics.npz). Measured: the law explains the
healthy wheel so well that the fitted torque terms are nearly zero; the command terms cut
the largest post-step residual by a third but biased the response to slow load changes by
3-6 %, so the committed model leaves them at 0 (docs/envelope.md).

**[R]** Near standstill (within ``zero_speed`` of 0 at either end of the sample) the
simulated wheel sticks and its friction chatters, so the Coulomb torque is taken as
unknown within ±τ_c there (set-membership: the residual is the distance from that
interval). Measured necessary: a wheel dwelling at ~0.001 rad/s after a slew left a
fault-free residual of 1.9e-3 N·m for 1.5 min. The torque ripple at a zero-speed
crossing (up to B·τ_m ≈ 6e-3 N·m for a sample, phase unknown) stays in the residual.

**[R]** Reversals (``reversal_speed`` > 0; 2 rad/s in the detector files): a wheel driven
bang-bang by the coupled body under another wheel's lost axis turns round at 0 inside a
6-s sample (−55 -> +5 -> −55 rad/s every 1.4 min at the ±5 V clip); the ramp's mean sign is
then wrong by up to 2 (residual spikes of 1-2.9e-3 N·m at each turn, the physics CUSUM's
last 5 healthy-wheel declarations of the envelope campaign, docs/envelope.md 6.3). The
Coulomb torque is taken as unknown within ±τ_c where the sample may hold a reversal: the
end speeds of opposite signs, or an end or the tachometer's mean within ``reversal_speed``
of 0. ``valid`` is 0 in the samples where the residual is set-membership (standstill or
reversal). A wheel held at 0 by a fault still shows: its residual is the distance of the
missing motor torque from ±τ_c.

Temperature: the bearing temperature is telemetered (``temperature_c``). When it is
unknown (``temperature_known: false``) the residual is the distance of the measured torque
from the set of healthy torques over ``temperature_low_c``..``temperature_high_c``: zero
when some temperature in that range explains the sample, else the nearer end's residual
(a set-membership residual). A fault's residual then shrinks by up to τ_v's spread over
the range times the speed (8e-5 N·m·s/rad·|ω|: 2e-3 N·m at 25 rad/s, a third of the
8 -> 3 V fault's; docs/envelope.md: 8 -> 4 V and 8 -> 0.5 V are lost).
"""

from __future__ import annotations

import json

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, FileParam, In, Out, Param, Rate, StateVar
from acsflow.blocks.detection import START
from acsflow.blocks.wheel import TRIM_PARAMS, viscous_coefficient
from acsflow.runtime.results import atomic_write

MODEL_FORMAT = "acsflow-physics-observer/1"
N_LAGS = 2
"""Correction lags per input (Δτ[k], Δτ[k−1]; Δū[k], Δū[k−1])."""


@ops.kernel_function
def mean_sign(speed_a, speed_b):
    """Mean of sgn ω over a linear ramp from ``speed_a`` to ``speed_b`` (rad/s), 1."""
    d = speed_b - speed_a
    moving = np.abs(d) > 1e-12
    return ops.where(moving, (np.abs(speed_b) - np.abs(speed_a)) / ops.where(moving, d, 1.0),
                     np.sign(speed_b))


@ops.kernel_function
def coulomb_known(speed_a, speed_b, mean_speed, zero_speed, reversal_speed):
    """1.0 where the Coulomb term of a sample is the ramp's, 0.0 where it is unknown in ±τ_c:
    the wheel within ``zero_speed`` (rad/s) of standstill at an end of the sample (it sticks
    and chatters there), or, with ``reversal_speed`` > 0, the sample may hold a reversal:
    the end speeds of opposite signs, or an end or the mean speed within ``reversal_speed``
    (rad/s) of 0 (a wheel in a bang-bang limit cycle turns round at 0 inside the 6 s; the
    ramp then misses the sign's mean by up to 2, up to 2.9e-3 N·m, docs/envelope.md 6.3)."""
    low = np.minimum(np.abs(speed_a), np.abs(speed_b))
    turn = (speed_a * speed_b < 0.0) | (np.minimum(low, np.abs(mean_speed)) < reversal_speed)
    return ops.where((low < zero_speed) | ((reversal_speed > 0.0) & turn), 0.0, 1.0)


@ops.kernel_function
def law_residual(command, torque, speed_a, speed_b, mean_speed, temperature_c, tau_c,
                 viscous_factor, kt, gd, known):
    """τ − τ̂_law (N·m) of one sample: the law without the correction, its viscous term at
    ``mean_speed`` (rad/s), its Coulomb term over a ramp ``speed_a`` -> ``speed_b``. Where
    the Coulomb term is not ``known`` (:func:`coulomb_known` 0.0), it may be anything in
    ±τ_c: the residual is then the distance from that interval (0 inside it)."""
    base = torque + kt * gd * command - viscous_coefficient(temperature_c,
                                                             viscous_factor) * mean_speed
    stuck = known < 0.5
    free = base - tau_c * mean_sign(speed_a, speed_b)
    dead = np.sign(base) * np.maximum(np.abs(base) - tau_c, 0.0)
    return ops.where(stuck, dead, free)


def save_model(path: str, c_tau, c_u, meta: dict) -> None:
    """Write a correction (coefficients on Δτ and Δū lags) with its JSON manifest."""
    manifest = json.dumps({"format": MODEL_FORMAT, **meta})
    atomic_write(path, lambda fh: np.savez(fh, c_tau=np.asarray(c_tau, float),
                                           c_u=np.asarray(c_u, float),
                                           _manifest=np.array(manifest)))


def read_model(path: str) -> dict:
    """PhysicsWheelObserver parameter values (c_tau, c_u) from a model file; ValueError
    (one line naming the file) for a damaged or foreign one."""
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["_manifest"]))
            c_tau, c_u = np.asarray(z["c_tau"], float), np.asarray(z["c_u"], float)
    except (OSError, ValueError, KeyError, EOFError) as exc:
        raise ValueError(f"{path}: not a physics-observer model ({exc})") from None
    if meta.get("format") != MODEL_FORMAT:
        raise ValueError(f"{path}: format {meta.get('format')!r}, expected {MODEL_FORMAT!r}")
    if c_tau.shape != (N_LAGS,) or c_u.shape != (N_LAGS,) or not (
            np.all(np.isfinite(c_tau)) and np.all(np.isfinite(c_u))):
        raise ValueError(f"{path}: c_tau and c_u must be {N_LAGS} finite numbers each")
    return {"c_tau": c_tau.tolist(), "c_u": c_u.tolist()}


class PhysicsWheelObserver(Block):
    """Healthy-wheel torque from its law.  r = τ − (−k_t·G_d·ū + τ_f(ω̄, T) + c·Δ)

    See the module docstring for the law, the correction and the unknown-temperature
    (set-membership) residual.

    Example
    -------
    ``observer: {type: PhysicsWheelObserver, params: {temperature_c: 23.0, start_s: 6.0}}``
    (in a diagram also ``model: models/physics.npz``, the correction file)
    """

    inputs = (In("command", (), "V", doc="6-s average of the ±5 V clipped command ū"),
              In("torque", (), "N*m", doc="6-s averaged measured reaction torque τ"),
              In("speed", (), "rad/s", doc="wheel speed sampled at the interval's end"),
              In("mean_speed", (), "rad/s",
                 doc="the interval's mean speed, tachometer; read when mean_speed_known"))
    outputs = (Out("estimate", (), "N*m", doc="τ̂, at temperature_c"),
               Out("residual", (), "N*m", doc="τ − τ̂; set-membership when T is unknown"),
               Out("valid", (), "1", doc="1 where the ramp's Coulomb term holds, 0 where the "
                   "residual is the distance from ±τ_c (standstill, reversal)"))
    params = (
        *TRIM_PARAMS,
        Param("temperature_known", True, unit="1", kind="bool",
              doc="T telemetered; false: set-membership residual over the range"),
        Param("temperature_low_c", 0.0, unit="degC", doc="T range low (T unknown)"),
        Param("temperature_high_c", 40.0, unit="degC", doc="T range high (T unknown)"),
        Param("mean_speed_known", False, unit="1", kind="bool",
              doc="true: the viscous term at mean_speed; false: at the trapezoid of the end "
                  "samples"),
        Param("c_tau", [0.0] * N_LAGS, unit="1", kind="array",
              doc="correction on Δτ[k], Δτ[k−1] (model file)"),
        Param("c_u", [0.0] * N_LAGS, unit="N*m/V", kind="array",
              doc="correction on Δū[k], Δū[k−1] (model file)"),
        Param("zero_speed", 0.2, unit="rad/s", low=0.0,
              doc="standstill band: Coulomb torque unknown in ±τ_c when the wheel is this "
                  "close to 0 at an end of the sample [R]"),
        Param("reversal_speed", 0.0, unit="rad/s", low=0.0,
              doc="reversal band (0: off): Coulomb torque unknown in ±τ_c when the end speeds "
                  "differ in sign or an end or the mean speed is this close to 0 [R]"),
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
        START,
    )
    states = (StateVar("history", size=6, initial=0.0,
                       doc="the previous speed, torque, command, the previous differences "
                           "Δτ, Δū, and 1 once a sample was seen"),)
    files = (FileParam("model", read_model, doc="correction model file: sets c_tau, c_u"),)
    rate = Rate.discrete("period_s")
    vectorized = False

    @classmethod
    def check_values(cls, values):
        if np.size(values["c_tau"]) != N_LAGS or np.size(values["c_u"]) != N_LAGS:
            return f"c_tau and c_u must have {N_LAGS} elements each"
        if values["temperature_low_c"] > values["temperature_high_c"]:
            return "temperature_low_c must not exceed temperature_high_c"
        return None

    @staticmethod
    def output(t, x, u, p):
        if t < p.start_s - 1e-9:
            return 0.0, u.torque, 1.0
        first = x[5] < 0.5
        speed_a = u.speed if first else x[0]
        dtau = 0.0 if first else u.torque - x[1]
        du = 0.0 if first else u.command - x[2]
        corr = p.c_tau[0] * dtau + p.c_tau[1] * x[3] + p.c_u[0] * du + p.c_u[1] * x[4]
        mean = u.mean_speed if p.mean_speed_known > 0.5 else 0.5 * (speed_a + u.speed)
        known = coulomb_known(speed_a, u.speed, mean, p.zero_speed, p.reversal_speed)
        r = law_residual(u.command, u.torque, speed_a, u.speed, mean, p.temperature_c,
                         p.tau_c, p.viscous_factor, p.kt, p.gd, known) - corr
        estimate = u.torque - r
        if p.temperature_known < 0.5:
            lo = law_residual(u.command, u.torque, speed_a, u.speed, mean, p.temperature_low_c,
                              p.tau_c, p.viscous_factor, p.kt, p.gd, known) - corr
            hi = law_residual(u.command, u.torque, speed_a, u.speed, mean,
                              p.temperature_high_c, p.tau_c, p.viscous_factor, p.kt, p.gd,
                              known) - corr
            if lo * hi <= 0.0:
                r = 0.0
            elif abs(lo) < abs(hi):
                r = lo
            else:
                r = hi
        return estimate, r, known

    @staticmethod
    def update(t, x, u, p, w):
        new = x.copy()
        if t < p.start_s - 1e-9:
            return new
        first = x[5] < 0.5
        new[0] = u.speed
        new[1] = u.torque
        new[2] = u.command
        new[3] = 0.0 if first else u.torque - x[1]
        new[4] = 0.0 if first else u.command - x[2]
        new[5] = 1.0
        return new


BLOCKS = (PhysicsWheelObserver,)


def features(command, torque) -> np.ndarray:
    """(B, T, 4) regressors of the correction: Δτ[k], Δτ[k−1], Δū[k], Δū[k−1]."""
    dtau = np.diff(torque, axis=1, prepend=torque[:, :1])
    du = np.diff(command, axis=1, prepend=command[:, :1])
    lag = lambda a: np.concatenate([np.zeros_like(a[:, :1]), a[:, :-1]], axis=1)  # noqa: E731
    return np.stack([dtau, lag(dtau), du, lag(du)], axis=-1)
