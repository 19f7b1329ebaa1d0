# The 4-wheel pyramid (pyramid4.yaml's geometry, acs_array4.yaml) with a detector slot on
# every wheel (../fdi/wheel_fdi.yaml: any detector of ../fdi/detectors/, the `detector`
# parameter, plus the fault identification), so a declaration names its wheel; the
# declarations and identified capabilities go to the array's Reconfiguration
# (acs.recovery: true derates or takes the wheel out and re-allocates; false: recovery
# off). The diagram the recovery campaign and array scenario files run on (`array:
# pyramid4`, fdi/scenarios/files.py; fdi/studies/recovery.py). Every acs_array4.yaml
# parameter is acs.NAME (`--set acs.w2_vbus_faults='[[10, 91, 0]]'`). Wheels w1..w4.
schema: 1
diagram: pyramid4_fdi
description: 4-wheel pyramid, a detector and identification per wheel, recovery
parameters:
  detector: ../fdi/detectors/physics_cusum.yaml   # every wheel's slot (detectors/*.yaml)
  model: ../../models/physics.npz                 # its trained file
  curves: ../../models/physics_cusum_thresholds.npz   # its threshold curves
  w1_temperature_c: 23.0     # bearing temperature, degC (wheel and detector)
  w2_temperature_c: 23.0     # bearing temperature, degC (wheel and detector)
  w3_temperature_c: 23.0     # bearing temperature, degC (wheel and detector)
  w4_temperature_c: 23.0     # bearing temperature, degC (wheel and detector)
  sample_s: 6.0
blocks:
  acs:
    type: acs_array4.yaml
    params:
      axes: [[0.5773502691896258, -0.5773502691896258, -0.5773502691896258, 0.5773502691896258],
             [0.5773502691896258, 0.5773502691896258, -0.5773502691896258, -0.5773502691896258],
             [0.5773502691896258, 0.5773502691896258, 0.5773502691896258, 0.5773502691896258]]
      roll_u_limit: 6.685    # V [R] (pyramid4.yaml)
      pitch_u_limit: 6.685
      yaw_u_limit: 11.547
      w1_temperature_c: $w1_temperature_c
      w2_temperature_c: $w2_temperature_c
      w3_temperature_c: $w3_temperature_c
      w4_temperature_c: $w4_temperature_c
      sample_s: $sample_s
  command_avg_split: {type: Demux4}
  clipped_avg_split: {type: Demux4}
  torque_avg_split: {type: Demux4}
  wheel_speed_split: {type: Demux4}
  speed_avg_split: {type: Demux4}
  fdi_w1: {type: ../fdi/wheel_fdi.yaml, params: {detector: $detector, model: $model, curves: $curves,
           temperature_c: $w1_temperature_c, sample_s: $sample_s, start_s: $sample_s}}
  fdi_w2: {type: ../fdi/wheel_fdi.yaml, params: {detector: $detector, model: $model, curves: $curves,
           temperature_c: $w2_temperature_c, sample_s: $sample_s, start_s: $sample_s}}
  fdi_w3: {type: ../fdi/wheel_fdi.yaml, params: {detector: $detector, model: $model, curves: $curves,
           temperature_c: $w3_temperature_c, sample_s: $sample_s, start_s: $sample_s}}
  fdi_w4: {type: ../fdi/wheel_fdi.yaml, params: {detector: $detector, model: $model, curves: $curves,
           temperature_c: $w4_temperature_c, sample_s: $sample_s, start_s: $sample_s}}
  flag: {type: Mux4}
  capability: {type: Mux4}
  residual: {type: Mux4}
  onset_min: {type: Mux4}
  v_bus: {type: Mux4}
  i_max: {type: Mux4}
  identifiable: {type: Mux4}
  kind: {type: Mux4}
  no_setpoint: {type: Constant, params: {value: 0.0}}   # the wheels have no own setpoint
outports:
  flag: flag.y               # declarations per wheel
  capability: capability.y   # identified capability per wheel (Reconfiguration's)
connections:
  - acs.command_avg -> command_avg_split.u
  - acs.clipped_avg -> clipped_avg_split.u
  - acs.torque_avg -> torque_avg_split.u
  - acs.wheel_speed -> wheel_speed_split.u
  - acs.speed_avg -> speed_avg_split.u
  - command_avg_split.a -> fdi_w1.command
  - clipped_avg_split.a -> fdi_w1.clipped
  - torque_avg_split.a -> fdi_w1.torque
  - wheel_speed_split.a -> fdi_w1.speed
  - speed_avg_split.a -> fdi_w1.mean_speed
  - no_setpoint.y -> fdi_w1.setpoint
  - fdi_w1.flag -> flag.a
  - fdi_w1.capability -> capability.a
  - fdi_w1.residual -> residual.a
  - fdi_w1.onset_min -> onset_min.a
  - fdi_w1.v_bus -> v_bus.a
  - fdi_w1.i_max -> i_max.a
  - fdi_w1.identifiable -> identifiable.a
  - fdi_w1.kind -> kind.a
  - command_avg_split.b -> fdi_w2.command
  - clipped_avg_split.b -> fdi_w2.clipped
  - torque_avg_split.b -> fdi_w2.torque
  - wheel_speed_split.b -> fdi_w2.speed
  - speed_avg_split.b -> fdi_w2.mean_speed
  - no_setpoint.y -> fdi_w2.setpoint
  - fdi_w2.flag -> flag.b
  - fdi_w2.capability -> capability.b
  - fdi_w2.residual -> residual.b
  - fdi_w2.onset_min -> onset_min.b
  - fdi_w2.v_bus -> v_bus.b
  - fdi_w2.i_max -> i_max.b
  - fdi_w2.identifiable -> identifiable.b
  - fdi_w2.kind -> kind.b
  - command_avg_split.c -> fdi_w3.command
  - clipped_avg_split.c -> fdi_w3.clipped
  - torque_avg_split.c -> fdi_w3.torque
  - wheel_speed_split.c -> fdi_w3.speed
  - speed_avg_split.c -> fdi_w3.mean_speed
  - no_setpoint.y -> fdi_w3.setpoint
  - fdi_w3.flag -> flag.c
  - fdi_w3.capability -> capability.c
  - fdi_w3.residual -> residual.c
  - fdi_w3.onset_min -> onset_min.c
  - fdi_w3.v_bus -> v_bus.c
  - fdi_w3.i_max -> i_max.c
  - fdi_w3.identifiable -> identifiable.c
  - fdi_w3.kind -> kind.c
  - command_avg_split.d -> fdi_w4.command
  - clipped_avg_split.d -> fdi_w4.clipped
  - torque_avg_split.d -> fdi_w4.torque
  - wheel_speed_split.d -> fdi_w4.speed
  - speed_avg_split.d -> fdi_w4.mean_speed
  - no_setpoint.y -> fdi_w4.setpoint
  - fdi_w4.flag -> flag.d
  - fdi_w4.capability -> capability.d
  - fdi_w4.residual -> residual.d
  - fdi_w4.onset_min -> onset_min.d
  - fdi_w4.v_bus -> v_bus.d
  - fdi_w4.i_max -> i_max.d
  - fdi_w4.identifiable -> identifiable.d
  - fdi_w4.kind -> kind.d
  - flag.y -> acs.flag
  - capability.y -> acs.capability
simulation: {dt: 0.01, duration: 5400.0, integrator: rk4, seed: 1}   # 90 min
log:
  every: 6.0
  signals: [acs.angle, acs.setpoint, acs.pointing, acs.pointing_lost, acs.wheel_speed,
            acs.v_bus, acs.i_max, acs.weight, acs.lost, acs.reconfigured, flag.y, capability.y,
            residual.y, onset_min.y, v_bus.y, i_max.y, identifiable.y, kind.y]
