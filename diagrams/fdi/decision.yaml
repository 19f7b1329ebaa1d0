# The decision half of the thesis's FDI scheme (Figure 3.8, sections 3.3.3-3.3.4): the
# residual filtered by a moving average (250 samples = 25 min, recall approach), compared
# with the threshold curves of the time since the last setpoint change, and a fault
# declared after 20 min outside the band, with its severity class (the torque deficit
# at the declaration: blocks.detection.severity_class, docs/envelope.md). Window, curves and persistence come from one
# threshold-curve file (`curves`, fdi/decision/thresholds.py; path relative to the file that sets it).
# The chain starts at t = start_s: the 6-s averages have no complete interval at t = 0.
schema: 1
diagram: decision
description: moving average, threshold comparator, 20-min persistence (Figure 3.8)
parameters:
  curves: ../../models/yaw_thresholds.npz   # threshold-curve file
  sample_s: 6.0                             # FDI sample period (0.1 min), s
  start_s: 6.0                              # first sample, s
  scale: 1.0                                # N*m per residual unit (k_t*G_d for volts)
  medium_at: 1.0e-3                         # torque deficit of a medium fault, N*m [R]
  large_at: 8.0e-3                          # torque deficit of a large fault, N*m [R]
inports:
  residual: {to: [filter.u], value: "0 N*m"}   # raw residual, N*m (V for the baseline)
  setpoint: {to: [band.setpoint], value: "0 rad"}   # the axis's setpoint, rad
outports:
  filtered: filter.y
  upper: band.upper
  lower: band.lower
  outside: band.outside
  since_min: band.since_min   # min since the last setpoint change (the curves' abscissa)
  flag: decision.flag
  onset_min: decision.onset_min
  severity: decision.severity   # 0 none, 1 small, 2 medium, 3 large
blocks:
  filter:   {type: MovingAverage, params: {curves: $curves, period_s: $sample_s, start_s: $start_s}}
  band:     {type: ThresholdComparator, params: {curves: $curves, period_s: $sample_s,
             start_s: $start_s}}
  decision: {type: PersistenceDecision, params: {curves: $curves, period_s: $sample_s,
             scale: $scale, medium_at: $medium_at, large_at: $large_at}}
connections:
  - filter.y -> band.residual
  - band.outside -> decision.outside
  - filter.y -> decision.residual
  - band.upper -> decision.upper
  - band.lower -> decision.lower
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [filter.y, band.upper, band.lower, decision.flag]}
