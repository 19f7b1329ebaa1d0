# A sequential decision in place of the thesis's 20-min persistence rule (decision.yaml):
# the residual averaged over a short window (the curves file's, 1 min for the physics
# detector), its band from the same curves file, and a two-sided CUSUM on the residual in
# band half-widths (CusumDecision, blocks/sequential.py), which declares within seconds of a
# large shift and accumulates evidence for a small one; it reports the estimated onset, the
# shift and a severity class (1 small, 2 medium, 3 large). Same inports and outports as
# decision.yaml, plus shift. k, h designed on fault-free envelope runs
# (fdi/studies/physics_detector.py: h = 2 x the largest statistic on the design runs).
schema: 1
diagram: decision_cusum
description: short moving average, band, two-sided CUSUM (sequential decision)
parameters:
  curves: ../../models/physics_cusum_thresholds.npz   # threshold-curve file (short window)
  k: 0.5                # CUSUM drift, band half-widths
  h: 18.0               # decision threshold, band half-widths
  cap: 1.5              # statistics capped at cap*h
  sample_s: 6.0         # FDI sample period, s
  start_s: 6.0          # first sample, s
  scale: 1.0            # N*m per residual unit
  medium_at: 1.0e-3     # torque deficit of a medium fault, N*m (as decision.yaml) [R]
  large_at: 8.0e-3      # torque deficit of a large fault, N*m [R]
inports:
  residual: {to: [filter.u], value: "0 N*m"}   # raw residual, N*m
  setpoint: {to: [band.setpoint], value: "0 rad"}             # the axis's setpoint, rad
outports:
  filtered: filter.y
  upper: band.upper
  lower: band.lower
  outside: band.outside
  since_min: band.since_min   # min since the last setpoint change
  flag: cusum.flag
  onset_min: cusum.onset_min
  shift: cusum.shift
  severity: cusum.severity
blocks:
  filter: {type: MovingAverage, params: {curves: $curves, period_s: $sample_s, start_s: $start_s}}
  band:   {type: ThresholdComparator, params: {curves: $curves, period_s: $sample_s,
           start_s: $start_s}}
  cusum:  {type: CusumDecision, params: {k: $k, h: $h, cap: $cap, period_s: $sample_s,
           start_s: $start_s, scale: $scale, medium_at: $medium_at, large_at: $large_at}}
connections:
  - filter.y -> band.residual
  - filter.y -> cusum.residual
  - band.upper -> cusum.upper
  - band.lower -> cusum.lower
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [filter.y, band.upper, band.lower, cusum.flag, cusum.severity]}
