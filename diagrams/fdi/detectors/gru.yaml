# Residual generator slot: the GRU rival (fdi/observers/gru_model.py GRUObserver, trained by
# `acsflow fdi train-gru`, recalled here with numpy), reading the referenced 6-s command,
# then the decision chain with its own threshold curves.
# Same ports as atdnn.yaml: swap them by the `type:` line.
schema: 1
diagram: gru
description: GRU residual generator and decision chain of one wheel
parameters:
  model: ../../../models/yaw_gru.npz         # trained GRU (acsflow fdi train-gru)
  curves: ../../../models/yaw_gru_thresholds.npz   # its threshold curves (acsflow fdi thresholds
                                                   #   --model models/yaw_gru.npz: 0 false alarms
                                                   #   on the 110 check runs)
  temperature_c: 23.0
  sample_s: 6.0
  start_s: 6.0
inports:
  command: {to: [reference.command], value: 2.105}
  clipped: {to: [], value: 2.105}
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
  observer:   {type: GRUObserver, params: {model: $model, period_s: $sample_s,
               start_s: $start_s}}
  decision:   {type: ../decision.yaml, params: {curves: $curves, sample_s: $sample_s,
               start_s: $start_s}}
connections:
  - speed_mean.y -> reference.speed
  - reference.referenced -> observer.command
  - observer.residual -> decision.residual
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [observer.residual, decision.filtered, decision.flag]}
