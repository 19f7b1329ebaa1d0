# One wheel's FDI slot with identification: any detector of detectors/ (the `detector`
# parameter; its declaration names this wheel) plus the physics residual (fdi/observers/
# physics.py) read by FaultIdentifier (fdi/observers/identification.py), which estimates
# the fault's bus voltage and current limit while the detector's flag is up. The
# identification has its own physics observer, so it works under any detector. Inports
# as the detector files (command, clipped, torque, speed, mean_speed, setpoint); outports
# the detector's plus the identification's.
schema: 1
diagram: wheel_fdi
description: one wheel's detector slot with fault identification
parameters:
  detector: detectors/physics_cusum.yaml          # the slot (detectors/*.yaml)
  model: ../../models/physics.npz                 # the detector's trained file
  curves: ../../models/physics_cusum_thresholds.npz   # the detector's threshold curves
  physics_model: ../../models/physics.npz         # the identification's residual (correction)
  temperature_c: 23.0                             # telemetered bearing temperature, degC
  sample_s: 6.0
  start_s: 6.0
inports:
  command: {to: [detect.command], value: 2.105}
  clipped: {to: [detect.clipped, physics.command, identify.command], value: 2.105}
  torque: {to: [detect.torque, physics.torque], value: 0.0}
  speed: {to: [detect.speed, physics.speed], value: 25.0}
  mean_speed: {to: [detect.mean_speed, physics.mean_speed, identify.speed], value: 25.0}
  setpoint: {to: [detect.setpoint], value: 0.0}
outports:
  residual: detect.residual
  filtered: detect.filtered
  upper: detect.upper
  lower: detect.lower
  outside: detect.outside
  flag: detect.flag
  onset_min: detect.onset_min
  severity: detect.severity
  v_bus: identify.v_bus              # identified bus voltage, V (8 V while unknown)
  v_bus_sigma: identify.v_bus_sigma
  i_max: identify.i_max              # identified current limit, A (1 A while unknown)
  i_max_sigma: identify.i_max_sigma
  identifiable: identify.identifiable
  kind: identify.kind                # 1 bus voltage, 2 current limit, 0 undecided
  capability: identify.capability    # fraction of the full-command current left (Reconfiguration)
blocks:
  detect: {type: $detector, params: {model: $model, curves: $curves,
           temperature_c: $temperature_c, sample_s: $sample_s, start_s: $start_s}}
  physics: {type: PhysicsWheelObserver, params: {model: $physics_model,
            temperature_c: $temperature_c, mean_speed_known: true, period_s: $sample_s,
            start_s: $start_s}}
  identify: {type: FaultIdentifier, params: {period_s: $sample_s, start_s: $start_s}}
connections:
  - physics.residual -> identify.residual
  - detect.flag -> identify.flag
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [detect.flag, identify.v_bus, identify.i_max, identify.identifiable]}
