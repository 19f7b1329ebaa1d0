# Residual generator slot: the physics-informed wheel observer (physics.yaml) with the
# sequential decision (../decision_cusum.yaml: 1-min average, band, two-sided CUSUM) in
# place of the 20-min persistence rule: large faults declared within a minute (docs/
# envelope.md). Same ports as atdnn.yaml (the CUSUM's shift estimate is inside:
# log it as DETECTOR/decision/cusum.shift).
schema: 1
diagram: physics_cusum
description: physics-informed residual generator and CUSUM decision of one wheel
parameters:
  model: ../../../models/physics.npz                 # correction (fdi/observers/physics.py)
  curves: ../../../models/physics_cusum_thresholds.npz   # 1-min band (CUSUM)
  k: 0.5                                             # CUSUM drift, half-widths
  h: 18.0                                            # CUSUM threshold, half-widths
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
  decision: {type: ../decision_cusum.yaml, params: {curves: $curves, k: $k, h: $h,
             sample_s: $sample_s,
             start_s: $start_s}}
connections:
  - observer.residual -> decision.residual
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [observer.residual, decision.filtered, decision.flag]}
