# The thesis's three orthogonal wheels (acs_array3.yaml, G = I: wheel i on body axis i)
# with a detector slot on every wheel (../fdi/wheel_fdi.yaml: any detector of
# ../fdi/detectors/, the `detector` parameter, plus the fault identification), so a
# declaration names its wheel; the declarations and identified capabilities go to the
# array's Reconfiguration (acs.recovery: true takes the declared wheel out: with 3 wheels
# there is no spare, so the lost axis goes to PointingError and the dump, which stop
# chasing it; false: recovery off). The detector-driven version of the N = 3 recovery
# study (tests/plant/array_recovery_study.py three-fdi; docs/recovery.md), as
# pyramid4_fdi.yaml is the pyramid's. Every acs_array3.yaml parameter is acs.NAME
# (`--set acs.w3_current_faults='[[20, 120, 0.15]]'`). Wheels w1..w3 (roll, pitch, yaw).
schema: 1
diagram: acs_array3_fdi
description: 3 orthogonal wheels, a detector and identification per wheel, recovery
parameters:
  detector: ../fdi/detectors/physics_cusum.yaml   # every wheel's slot (detectors/*.yaml)
  model: ../../models/physics.npz                 # its trained file
  curves: ../../models/physics_cusum_thresholds.npz   # its threshold curves
  w1_temperature_c: 23.0     # bearing temperature, degC (wheel and detector)
  w2_temperature_c: 23.0     # bearing temperature, degC (wheel and detector)
  w3_temperature_c: 23.0     # bearing temperature, degC (wheel and detector)
  sample_s: 6.0
blocks:
  acs:
    type: acs_array3.yaml
    params:
      w1_temperature_c: $w1_temperature_c
      w2_temperature_c: $w2_temperature_c
      w3_temperature_c: $w3_temperature_c
      sample_s: $sample_s
  command_avg_split: {type: Demux}
  clipped_avg_split: {type: Demux}
  torque_avg_split: {type: Demux}
  wheel_speed_split: {type: Demux}
  speed_avg_split: {type: Demux}
  setpoint_split: {type: Demux}
  fdi_w1: {type: ../fdi/wheel_fdi.yaml, params: {detector: $detector, model: $model, curves: $curves,
           temperature_c: $w1_temperature_c, sample_s: $sample_s, start_s: $sample_s}}
  fdi_w2: {type: ../fdi/wheel_fdi.yaml, params: {detector: $detector, model: $model, curves: $curves,
           temperature_c: $w2_temperature_c, sample_s: $sample_s, start_s: $sample_s}}
  fdi_w3: {type: ../fdi/wheel_fdi.yaml, params: {detector: $detector, model: $model, curves: $curves,
           temperature_c: $w3_temperature_c, sample_s: $sample_s, start_s: $sample_s}}
  flag: {type: Mux}
  capability: {type: Mux}
  residual: {type: Mux}
  onset_min: {type: Mux}
  v_bus: {type: Mux}
  i_max: {type: Mux}
  identifiable: {type: Mux}
  kind: {type: Mux}
outports:
  flag: flag.y               # declarations per wheel
  capability: capability.y   # identified capability per wheel (Reconfiguration's)
connections:
  - acs.command_avg -> command_avg_split.u
  - acs.clipped_avg -> clipped_avg_split.u
  - acs.torque_avg -> torque_avg_split.u
  - acs.wheel_speed -> wheel_speed_split.u
  - acs.speed_avg -> speed_avg_split.u
  - acs.setpoint -> setpoint_split.u
  - command_avg_split.x -> fdi_w1.command
  - clipped_avg_split.x -> fdi_w1.clipped
  - torque_avg_split.x -> fdi_w1.torque
  - wheel_speed_split.x -> fdi_w1.speed
  - speed_avg_split.x -> fdi_w1.mean_speed
  - setpoint_split.x -> fdi_w1.setpoint
  - fdi_w1.flag -> flag.a
  - fdi_w1.capability -> capability.a
  - fdi_w1.residual -> residual.a
  - fdi_w1.onset_min -> onset_min.a
  - fdi_w1.v_bus -> v_bus.a
  - fdi_w1.i_max -> i_max.a
  - fdi_w1.identifiable -> identifiable.a
  - fdi_w1.kind -> kind.a
  - command_avg_split.y -> fdi_w2.command
  - clipped_avg_split.y -> fdi_w2.clipped
  - torque_avg_split.y -> fdi_w2.torque
  - wheel_speed_split.y -> fdi_w2.speed
  - speed_avg_split.y -> fdi_w2.mean_speed
  - setpoint_split.y -> fdi_w2.setpoint
  - fdi_w2.flag -> flag.b
  - fdi_w2.capability -> capability.b
  - fdi_w2.residual -> residual.b
  - fdi_w2.onset_min -> onset_min.b
  - fdi_w2.v_bus -> v_bus.b
  - fdi_w2.i_max -> i_max.b
  - fdi_w2.identifiable -> identifiable.b
  - fdi_w2.kind -> kind.b
  - command_avg_split.z -> fdi_w3.command
  - clipped_avg_split.z -> fdi_w3.clipped
  - torque_avg_split.z -> fdi_w3.torque
  - wheel_speed_split.z -> fdi_w3.speed
  - speed_avg_split.z -> fdi_w3.mean_speed
  - setpoint_split.z -> fdi_w3.setpoint
  - fdi_w3.flag -> flag.c
  - fdi_w3.capability -> capability.c
  - fdi_w3.residual -> residual.c
  - fdi_w3.onset_min -> onset_min.c
  - fdi_w3.v_bus -> v_bus.c
  - fdi_w3.i_max -> i_max.c
  - fdi_w3.identifiable -> identifiable.c
  - fdi_w3.kind -> kind.c
  - flag.y -> acs.flag
  - capability.y -> acs.capability
simulation: {dt: 0.01, duration: 5400.0, integrator: rk4, seed: 1}   # 90 min
log:
  every: 6.0
  signals: [acs.angle, acs.setpoint, acs.pointing, acs.pointing_lost, acs.wheel_speed,
            acs.v_bus, acs.i_max, acs.weight, acs.lost, acs.reconfigured, flag.y, capability.y,
            residual.y, onset_min.y, v_bus.y, i_max.y, identifiable.y, kind.y]
