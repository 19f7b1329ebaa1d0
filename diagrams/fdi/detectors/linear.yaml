# Residual generator slot: the linear wheel model (fdi/observers/linear.py LinearWheelObserver,
# eq 2.13 with the driver lag), reading the referenced 6-s average of the command as the
# wheel's +-5 V clip passes it, then the decision chain with its own threshold curves.
# Same ports as atdnn.yaml: swap them by the `type:` line.
schema: 1
diagram: linear
description: linear-wheel residual generator and decision chain of one wheel
parameters:
  model: none                               # not read: this generator has no trained file
  curves: ../../../models/yaw_linear_thresholds.npz   # its threshold curves
  temperature_c: 23.0
  sample_s: 6.0
  start_s: 6.0
inports:
  command: {to: [], value: 2.105}
  clipped: {to: [reference.command], value: 2.105}
  torque: {to: [observer.torque], value: 0.0}
  speed: {to: [speed_mean.u], value: 25.0}
  mean_speed: {to: [], value: 25.0}                  # 6-s mean wheel speed, rad/s (unused)
  setpoint: {to: [decision.setpoint], value: 0.0}
outports:
  residual: observer.residual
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
  observer:   {type: LinearWheelObserver, params: {period_s: $sample_s, start_s: $start_s}}
  decision:   {type: ../decision.yaml, params: {curves: $curves, sample_s: $sample_s,
               start_s: $start_s}}
connections:
  - speed_mean.y -> reference.speed
  - reference.referenced -> observer.command
  - observer.residual -> decision.residual
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [observer.residual, decision.filtered, decision.flag]}
