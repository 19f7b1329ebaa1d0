# Residual generator slot: the trivial baseline: the referenced command itself (V), no model
# (on this plant it detects as well as the ATDNN: docs/results.md), then the decision
# chain with its own threshold curves.
# Same ports as atdnn.yaml: swap them by the `type:` line.
schema: 1
diagram: baseline
description: baseline residual generator (command minus trim) and decision chain of one wheel
parameters:
  model: none                               # not read: this generator has no trained file
  curves: ../../../models/yaw_baseline_thresholds.npz   # its threshold curves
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
  residual: reference.referenced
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
  decision:   {type: ../decision.yaml, params: {curves: $curves, sample_s: $sample_s,
               start_s: $start_s, scale: 5.51e-3}}   # k_t*G_d, N*m/V: the deficit in N*m
connections:
  - speed_mean.y -> reference.speed
  - reference.referenced -> decision.residual
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [reference.referenced, decision.filtered, decision.flag]}
