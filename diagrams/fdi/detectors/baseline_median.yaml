# Residual generator slot: the baseline (baseline.yaml: the referenced command itself, V, no
# model) through a 5-sample moving median (MovingMedian: one outlying 6-s sample does not
# move it), then the decision chain with its own threshold curves (designed on the one-axis
# runs: `acsflow fdi thresholds --detector baseline_median`).
# Same ports as atdnn.yaml: swap them by the `type:` line.
schema: 1
diagram: baseline_median
description: baseline residual (command minus trim) through a 5-sample median, decision chain
parameters:
  model: none                               # not read: this generator has no trained file
  curves: ../../../models/yaw_baseline_thresholds.npz   # threshold curves (the baseline's)
  temperature_c: 23.0
  sample_s: 6.0
  start_s: 6.0
inports:
  command: {to: [reference.command], value: 2.105}
  clipped: {to: [], value: 2.105}
  torque: {to: [], value: 0.0}
  speed: {to: [speed_mean.u], value: 25.0}
  mean_speed: {to: [], value: 25.0}                  # 6-s mean wheel speed, rad/s (unused)
  setpoint: {to: [decision.setpoint], value: 0.0}
outports:
  residual: median.y
  filtered: decision.filtered
  upper: decision.upper
  lower: decision.lower
  outside: decision.outside
  since_min: decision.since_min
  flag: decision.flag
  onset_min: decision.onset_min
  severity: decision.severity   # 0 none, 1 small, 2 medium, 3 large
blocks:
  speed_mean: {type: IntervalMean, params: {period_s: $sample_s, start_s: $start_s}}
  reference:  {type: TrimReference, params: {temperature_c: $temperature_c}}
  median:     {type: MovingMedian, params: {period_s: $sample_s, start_s: $start_s}}
  decision:   {type: ../decision.yaml, params: {curves: $curves, sample_s: $sample_s,
               start_s: $start_s, scale: 5.51e-3}}   # k_t*G_d, N*m/V: the deficit in N*m
connections:
  - speed_mean.y -> reference.speed
  - reference.referenced -> median.u
  - median.y -> decision.residual
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [median.y, decision.filtered, decision.flag]}
