# Residual generator slot: the physics-informed wheel observer (fdi/observers/physics.py
# PhysicsWheelObserver: the healthy wheel's torque law, eq 2.12/2.17/2.21, steady-state
# gain k_t*G_d by construction, plus a zero-DC correction fitted on fault-free envelope runs,
# models/physics.npz), then the thesis's decision chain (decision.yaml: 25-min average,
# band, 20-min persistence) with its curves designed on envelope runs
# (fdi/studies/physics_detector.py). It reads the clipped 6-s command and the sampled wheel speed.
# The bearing temperature is telemetered (temperature_c); with temperature_known: false
# the residual is set-membership over 0-40 degC (docs/envelope.md: 8 -> 4 V is then lost).
# Same ports as atdnn.yaml: swap them by the `type:` line; physics_cusum.yaml has the
# CUSUM decision instead.
schema: 1
diagram: physics
description: physics-informed residual generator and 20-min decision of one wheel
parameters:
  model: ../../../models/physics.npz                 # correction (fdi/observers/physics.py)
  curves: ../../../models/physics_thresholds.npz     # its threshold curves
  temperature_c: 23.0                                # telemetered bearing temperature, degC
  temperature_known: true                            # false: telemetry lost
  mean_speed_known: true                             # false: the trapezoid of the end speeds
  reversal_speed: 2.0                                # rad/s: Coulomb unknown where the wheel may turn round in a sample (0: off) [R]
  sample_s: 6.0
  start_s: 6.0
inports:
  command: {to: [], value: 2.105}
  clipped: {to: [observer.command], value: 2.105}
  torque: {to: [observer.torque], value: 0.0}
  speed: {to: [observer.speed], value: 25.0}
  mean_speed: {to: [observer.mean_speed], value: 25.0}   # 6-s mean wheel speed (tachometer), rad/s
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
  observer: {type: PhysicsWheelObserver, params: {model: $model, temperature_c: $temperature_c,
             temperature_known: $temperature_known,
             mean_speed_known: $mean_speed_known, reversal_speed: $reversal_speed,
             period_s: $sample_s, start_s: $start_s}}
  decision: {type: ../decision.yaml, params: {curves: $curves, sample_s: $sample_s,
             start_s: $start_s}}
connections:
  - observer.residual -> decision.residual
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [observer.residual, decision.filtered, decision.flag]}
