# FDI of the three-axis ACS (thesis section 4.1.3, the future work's three observers):
# one detector per wheel (a residual generator slot + the decision chain of Figure 3.8),
# each reading its own axis of the acs.yaml vectors, so a flag names the faulty wheel
# (isolation; `isolated`: the flags through the fault-propagation masking of
# isolation_mask.yaml, docs/envelope.md 6.3). Used as a subsystem beside ../acs.yaml
# (patterns/F1.yaml, F2.yaml); the detectors are chosen by the `detector` parameter, the
# `type:` of the three (detectors/atdnn.yaml, linear.yaml, baseline.yaml, ...; give each
# its *_curves). Vectors are [roll, pitch, yaw].
schema: 1
diagram: fdi_acs
description: three detectors, one per wheel, on the coupled ACS's telemetry
parameters:
  detector: detectors/atdnn.yaml   # every wheel's residual generator (detectors/*.yaml)
  roll_model: ../../models/roll.npz
  roll_curves: ../../models/roll_thresholds.npz
  roll_linear_curves: ../../models/roll_linear_thresholds.npz
  pitch_model: ../../models/pitch.npz
  pitch_curves: ../../models/pitch_thresholds.npz
  pitch_linear_curves: ../../models/pitch_linear_thresholds.npz
  yaw_model: ../../models/yaw.npz
  yaw_curves: ../../models/yaw_thresholds.npz
  yaw_linear_curves: ../../models/yaw_linear_thresholds.npz
  roll_temperature_c: 23.0     # telemetered bearing temperatures, degC
  pitch_temperature_c: 23.0
  yaw_temperature_c: 23.0
  sample_s: 6.0                # s
inports:
  command: {to: [command_split.u], value: [0.0, 0.0, 0.0]}
  clipped: {to: [clipped_split.u], value: [0.0, 0.0, 0.0]}
  torque: {to: [torque_split.u], value: [0.0, 0.0, 0.0]}
  speed: {to: [speed_split.u], value: [0.0, 0.0, 0.0]}
  mean_speed: {to: [mean_speed_split.u], value: [25.0, 25.0, 25.0]}   # 6-s mean speeds, rad/s
  setpoint: {to: [setpoint_split.u], value: [0.0, 0.0, 0.0]}
outports:
  residual: residual.y
  filtered: filtered.y
  upper: upper.y
  lower: lower.y
  outside: outside.y
  flag: flag.y
  onset_min: onset.y
  severity: severity.y   # 0 none, 1 small, 2 medium, 3 large
  isolated: isolation.flag   # the flags through the isolation logic (isolation_mask.yaml)
  held: isolation.held       # 1 while a wheel's declaration is held by another's larger one
blocks:
  command_split: {type: Demux}
  clipped_split: {type: Demux}
  torque_split: {type: Demux}
  speed_split: {type: Demux}
  mean_speed_split: {type: Demux}
  setpoint_split: {type: Demux}
  detect_roll: {type: $detector, params: {model: $roll_model, curves: $roll_curves, temperature_c: $roll_temperature_c, sample_s: $sample_s, start_s: $sample_s}}
  detect_pitch: {type: $detector, params: {model: $pitch_model, curves: $pitch_curves, temperature_c: $pitch_temperature_c, sample_s: $sample_s, start_s: $sample_s}}
  detect_yaw: {type: $detector, params: {model: $yaw_model, curves: $yaw_curves, temperature_c: $yaw_temperature_c, sample_s: $sample_s, start_s: $sample_s}}
  residual: {type: Mux}
  filtered: {type: Mux}
  upper: {type: Mux}
  lower: {type: Mux}
  outside: {type: Mux}
  flag: {type: Mux}
  onset: {type: Mux}
  severity: {type: Mux}
  isolation: {type: isolation_mask.yaml, params: {sample_s: $sample_s}}
connections:
  - command_split.x -> detect_roll.command
  - clipped_split.x -> detect_roll.clipped
  - torque_split.x -> detect_roll.torque
  - speed_split.x -> detect_roll.speed
  - mean_speed_split.x -> detect_roll.mean_speed
  - setpoint_split.x -> detect_roll.setpoint
  - detect_roll.residual -> residual.a
  - detect_roll.filtered -> filtered.a
  - detect_roll.upper -> upper.a
  - detect_roll.lower -> lower.a
  - detect_roll.outside -> outside.a
  - detect_roll.flag -> flag.a
  - detect_roll.onset_min -> onset.a
  - detect_roll.severity -> severity.a
  - command_split.y -> detect_pitch.command
  - clipped_split.y -> detect_pitch.clipped
  - torque_split.y -> detect_pitch.torque
  - speed_split.y -> detect_pitch.speed
  - mean_speed_split.y -> detect_pitch.mean_speed
  - setpoint_split.y -> detect_pitch.setpoint
  - detect_pitch.residual -> residual.b
  - detect_pitch.filtered -> filtered.b
  - detect_pitch.upper -> upper.b
  - detect_pitch.lower -> lower.b
  - detect_pitch.outside -> outside.b
  - detect_pitch.flag -> flag.b
  - detect_pitch.onset_min -> onset.b
  - detect_pitch.severity -> severity.b
  - command_split.z -> detect_yaw.command
  - clipped_split.z -> detect_yaw.clipped
  - torque_split.z -> detect_yaw.torque
  - speed_split.z -> detect_yaw.speed
  - mean_speed_split.z -> detect_yaw.mean_speed
  - setpoint_split.z -> detect_yaw.setpoint
  - detect_yaw.residual -> residual.c
  - detect_yaw.filtered -> filtered.c
  - detect_yaw.upper -> upper.c
  - detect_yaw.lower -> lower.c
  - detect_yaw.outside -> outside.c
  - detect_yaw.flag -> flag.c
  - detect_yaw.onset_min -> onset.c
  - detect_yaw.severity -> severity.c
  - flag.y -> isolation.flag
  - severity.y -> isolation.severity
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [residual.y, filtered.y, flag.y]}
