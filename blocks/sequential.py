"""Sequential fault decision: a two-sided CUSUM test on the residual against its band.

The thesis declares a fault after the filtered residual has stayed outside its band for
20 minutes (section 3.3.4) and names sequential tests as the alternative (chapter 1:
"generalized likelihood ratio test, and sequential probability ratio test"). Page's CUSUM
is the sequential probability ratio test restarted at every sample, the optimal detector
of a mean shift of known size (Lorden): it reacts within a few samples to a large shift and
accumulates evidence for a small one.
"""

from __future__ import annotations

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Out, Param, Rate, StateVar
from acsflow.blocks.detection import SEVERITY_PARAMS, START, check_severity, severity_class


@ops.kernel_function
def cusum_step(g, n, s, z, k, cap):
    """One CUSUM step on the side of evidence ``z``: (g', n', s').

    g' = min(max(0, g + z - k), cap); n' counts the samples of the current run (since g
    last was 0; 0 when g' = 0) and s' sums their z (uncapped: s'/n' estimates the shift).
    ``z`` and ``k`` are in the same unit (here band half-widths)."""
    grown = g + z - k
    run = grown > 0.0
    return (ops.clip(grown, 0.0, cap), ops.where(run, n + 1.0, 0.0), ops.where(run, s + z, 0.0))


class CusumDecision(Block):
    """Two-sided CUSUM on the residual in band units.  z = (r − c)/w,  g⁺ = max(0, g⁺ + z − k)

    c = (U + L)/2 and w = (U − L)/2 are the centre and half-width of the residual's band
    (the ThresholdComparator's ``upper``/``lower``, so the test follows the band's shape
    after a setpoint change); g⁻ accumulates −z the same way. A fault is declared while
    g⁺ ≥ h or g⁻ ≥ h. Each statistic is capped at ``cap``·h so that the flag drops within
    a bounded number of samples once the fault is removed (the thesis's flag is not
    latched either).

    Outputs besides the flag, for isolation (thesis section 3.3, "fault location, fault
    occurrence time and even fault magnitude symptoms such as small, medium, large"):

    * ``onset_min``: Page's change-point estimate, the first sample of the current run of
      g > 0 on the alarming side: t − (n − 1)·period (−1 while no fault is declared);
    * ``shift``: the estimated mean shift in half-widths, the mean of z over that run
      (0 while no fault is declared);
    * ``severity``: 1 small, 2 medium, 3 large: the class of the torque deficit
      |shift|·w·scale [N·m] against ``medium_at`` and ``large_at`` [N·m]
      (blocks.detection.severity_class, the same rule as PersistenceDecision's; 0 while no
      fault is declared). **[R]** The thesis names the classes but gives no boundaries;
      docs/envelope.md calibrates them against fdi/scenarios/campaign.py's classes.

    Example
    -------
    ``cusum: {type: CusumDecision, params: {k: 0.5, h: 4.0}}`` fed by a
    ThresholdComparator's ``upper``/``lower`` and the residual.
    """

    inputs = (In("residual", unit="N*m"), In("upper", unit="N*m"), In("lower", unit="N*m"))
    outputs = (
        Out("flag", unit="1"),
        Out("onset_min", unit="min"),
        Out("shift", unit="1"),
        Out("severity", unit="1"),
        Out("statistic", unit="1"),
    )
    params = (
        Param("k", 0.5, unit="1", low=0.0, doc="drift, band half-widths"),
        Param("h", 4.0, unit="1", low=0.0, low_open=True, doc="decision threshold"),
        Param("cap", 1.5, unit="1", low=1.0, doc="statistics capped at cap*h"),
        *SEVERITY_PARAMS,
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
        START,
    )
    states = (StateVar("g_plus", doc="g⁺, statistic in half-widths"),
              StateVar("n_plus", "samples", doc="n⁺, run length"),
              StateVar("s_plus", doc="s⁺, sum of z over the run"),
              StateVar("g_minus", doc="g⁻"), StateVar("n_minus", "samples", doc="n⁻"),
              StateVar("s_minus", doc="s⁻, sum of −z over the run"))
    rate = Rate.discrete("period_s")

    @classmethod
    def check_values(cls, values):
        return check_severity(values)

    @staticmethod
    def update(t, x, u, p, w):
        half = ops.where(u.upper > u.lower, 0.5 * (u.upper - u.lower), 1e-300)
        z = (u.residual - 0.5 * (u.upper + u.lower)) / half
        gp, n_p, sp = cusum_step(x[0], x[1], x[2], z, p.k, p.cap * p.h)
        gm, n_m, sm = cusum_step(x[3], x[4], x[5], -z, p.k, p.cap * p.h)
        on = t >= p.start_s - 1e-9  # before the first sample: the statistics stay
        return (ops.where(on, gp, x[0]), ops.where(on, n_p, x[1]), ops.where(on, sp, x[2]),
                ops.where(on, gm, x[3]), ops.where(on, n_m, x[4]), ops.where(on, sm, x[5]))

    @staticmethod
    def output(t, x, u, p):
        half = ops.where(u.upper > u.lower, 0.5 * (u.upper - u.lower), 1e-300)
        z = (u.residual - 0.5 * (u.upper + u.lower)) / half
        gp, n_p, sp = cusum_step(x[0], x[1], x[2], z, p.k, p.cap * p.h)
        gm, n_m, sm = cusum_step(x[3], x[4], x[5], -z, p.k, p.cap * p.h)
        up = gp >= gm  # the side with more evidence speaks
        g = ops.where(up, gp, gm)
        n = ops.where(up, n_p, n_m)
        on = t >= p.start_s - 1e-9
        declared = (g >= p.h) & on
        flag = ops.where(declared, 1.0, 0.0)
        onset = ops.where(declared, (t - (n - 1.0) * p.period_s) / 60.0, -1.0)
        size = ops.where(up, sp, sm) / ops.where(n > 0.0, n, 1.0)
        shift = ops.where(declared, ops.where(up, size, -size), 0.0)
        cls = severity_class(ops.where(size < 0.0, -size, size) * half * p.scale, p.medium_at,
                             p.large_at)
        return flag, onset, shift, ops.where(declared, cls, 0.0), ops.where(on, g, 0.0)


BLOCKS = (CusumDecision,)
