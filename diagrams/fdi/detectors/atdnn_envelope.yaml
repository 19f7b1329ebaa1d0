# Residual generator slot: the ATDNN trained over the operating envelope (models/AXIS_envelope.npz,
# `make atdnn-envelope`, docs/envelope.md section 8): the thesis's 6x3x1 network with adaptive
# delays, the same ATDNNObserver block as atdnn.yaml, reading the referenced 6-s average of the
# command as the wheel's +-5 V clip passes it (the network was trained on that: slews of up to
# 20 deg drive the PID's raw command to 80 V), then the decision chain. Same ports as
# atdnn.yaml: swap them by the `type:` line.
schema: 1
diagram: atdnn_envelope
description: envelope-trained ATDNN residual generator and decision chain of one wheel
parameters:
  model: ../../../models/yaw_envelope.npz              # trained observer (fdi/observers/model.py)
  curves: ../../../models/yaw_envelope_thresholds.npz  # its threshold curves (envelope design runs)
  temperature_c: 23.0                       # telemetered bearing temperature, degC
  sample_s: 6.0                             # s
  start_s: 6.0                              # first complete 6-s sample, s
inports:
  command: {to: [], value: 2.105}                    # 6-s averaged command, V
  clipped: {to: [reference.command], value: 2.105}   # 6-s average of the clipped command, V
  torque: {to: [observer.torque], value: 0.0}        # 6-s averaged reaction torque, N*m
  speed: {to: [speed_mean.u], value: 25.0}           # sampled wheel speed, rad/s
  mean_speed: {to: [], value: 25.0}                  # 6-s mean wheel speed, rad/s (unused)
  setpoint: {to: [decision.setpoint], value: 0.0}    # rad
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
  observer:   {type: ATDNNObserver, params: {model: $model, period_s: $sample_s,
               start_s: $start_s}}
  decision:   {type: ../decision.yaml, params: {curves: $curves, sample_s: $sample_s,
               start_s: $start_s}}
connections:
  - speed_mean.y -> reference.speed
  - reference.referenced -> observer.command
  - observer.residual -> decision.residual
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [observer.residual, decision.filtered, decision.flag]}
