# Residual generator slot: generator A confirmed by generator B (`acsflow fdi ... --detector
# A&B`, e.g. atdnn&linear). Each runs with its own decision chain (its own threshold
# curves); a fault is declared after 20 min outside *both* bands (the product of the two
# comparators' outputs into one PersistenceDecision). A and B are detector files of this
# folder, chosen by a_detector / b_detector (their `type:`); the residual, filtered
# residual and band shown are A's. Same ports as atdnn.yaml: swap them by the `type:` line.
schema: 1
diagram: confirmed
description: residual generator A confirmed by B, 20 min outside both bands
parameters:
  a_detector: atdnn.yaml                    # generator A
  model: ../../../models/yaw.npz            # A's trained file (none: no file)
  curves: ../../../models/yaw_thresholds.npz   # A's threshold curves
  b_detector: linear.yaml                   # generator B, the confirmer
  b_model: none                             # B's trained file
  b_curves: ../../../models/yaw_linear_thresholds.npz   # B's threshold curves
  temperature_c: 23.0                       # degC
  sample_s: 6.0                             # s
  start_s: 6.0                              # s
inports:
  command: {to: [a.command, b.command], value: 2.105}
  clipped: {to: [a.clipped, b.clipped], value: 2.105}
  torque: {to: [a.torque, b.torque], value: 0.0}
  speed: {to: [a.speed, b.speed], value: 25.0}
  mean_speed: {to: [a.mean_speed, b.mean_speed], value: 25.0}
  setpoint: {to: [a.setpoint, b.setpoint], value: 0.0}
outports:
  residual: a.residual
  filtered: a.filtered
  upper: a.upper
  lower: a.lower
  outside: both.y
  since_min: a.since_min
  flag: decision.flag
  onset_min: decision.onset_min
  severity: decision.severity   # A's torque deficit at the declaration
blocks:
  a: {type: $a_detector, params: {model: $model, curves: $curves, temperature_c: $temperature_c,
      sample_s: $sample_s, start_s: $start_s}}
  b: {type: $b_detector, params: {model: $b_model, curves: $b_curves,
      temperature_c: $temperature_c, sample_s: $sample_s, start_s: $start_s}}
  both: {type: Product}
  decision: {type: PersistenceDecision, params: {curves: $curves, period_s: $sample_s}}
connections:
  - a.outside -> both.a
  - b.outside -> both.b
  - both.y -> decision.outside
  - a.filtered -> decision.residual
  - a.upper -> decision.upper
  - a.lower -> decision.lower
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [a.residual, b.residual, both.y, decision.flag]}
