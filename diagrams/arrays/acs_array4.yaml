# The three-axis ACS on an array of 4 wheels of any geometry (docs/recovery.md): as
# acs_array3.yaml (gyrostat body, h_w = G*(J*Omega), tau_w = G*tau_i, three PIDs, torque
# allocation by the weighted minimum-norm pseudo-inverse, momentum dumping on the array's
# total momentum, recovery from per-wheel declarations), with a fourth wheel and the null
# space it opens: NullSpaceSteering drives the wheel speeds along it towards their initial
# speeds (the bias) without any body torque, and ShortfallCompensation has the other wheels
# deliver what a short wheel (its current below its command) did not, every step, before
# any declaration (accommodation, on with `recovery`). `axes` is the 3x4 spin-axis matrix; its default
# is the 4-wheel pyramid: azimuths 45, 135, 225, 315 deg, elevation atan(1/sqrt 2) =
# 35.26 deg [R] (the spin axes along the cube's diagonals, G*G^T = 4/3*I: every body axis
# gets the same torque and momentum capacity, 2.31x one wheel's torque about its own axis).
# pyramid4.yaml and ortho_skew4.yaml run it with their geometries.
# Wheels are w1..w4; body vectors are [x, y, z].
schema: 1
diagram: acs_array4
description: three-axis ACS, 4 wheels of any geometry, allocation, null space, recovery
parameters:
  # spin axes G (3x4, columns): the pyramid, g_i = (+-1, +-1, 1)/sqrt(3)
  axes: [[0.5773502691896258, -0.5773502691896258, -0.5773502691896258, 0.5773502691896258],
         [0.5773502691896258, 0.5773502691896258, -0.5773502691896258, -0.5773502691896258],
         [0.5773502691896258, 0.5773502691896258, 0.5773502691896258, 0.5773502691896258]]
  inertia: [17.0, 15.0, 22.0]   # principal moments, kg*m^2 (Table 2.3)
  rate0: [0.0, 0.0, 0.0]        # initial body rates, rad/s
  angle0: [0.0, 0.0, 0.0]       # initial roll, pitch, yaw, rad
  gyrostat: true
  # initial wheel speeds (rad/s) and bearing temperatures (degC); the trims follow
  w1_omega0: 25.0
  w2_omega0: 25.0
  w3_omega0: 25.0
  w4_omega0: 25.0
  w1_temperature_c: 23.0
  w2_temperature_c: 23.0
  w3_temperature_c: 23.0
  w4_temperature_c: 23.0
  # momentum dumping on the array's total momentum (ArrayMomentumDump)
  momentum_dump: true
  dump_gain: 5.0e-3             # 1/s
  dump_torque_max: 5.0e-4       # N*m per axis
  dump_deadband: 0.1            # N*m*s per axis
  dump_damping: 0.03            # 1/s
  dump_lost_damping: 0.01       # 1/s, despin along a lost axis [R]
  # PID gains per body axis (acsflow design-pid: K_d = -60*I, z_c1 = 0.2, z_c2 = 0.002)
  roll_kd: -1020.0
  roll_z1: 0.2
  roll_z2: 0.002
  pitch_kd: -900.0
  pitch_z1: 0.2
  pitch_z2: 0.002
  yaw_kd: -1320.0
  yaw_z1: 0.2
  yaw_z2: 0.002
  # V, anti-windup level per axis (attitude_pids.yaml [R]: |G*t|_j + (5 - t)/max_i |A_ij|
  # with t = 2.105 V, the 25-rad/s trim; pyramid: A = 3/4*G^T, |A_ij| = 0.433)
  roll_u_limit: 6.685
  pitch_u_limit: 6.685
  yaw_u_limit: 11.547
  # null-space steering towards the initial speeds (NullSpaceSteering)
  null_gain: 0.014              # V*s/rad (100-s time constant) [R]
  null_command_max: 0.5         # V per wheel [R]
  # setpoint schedules per body axis (deg; changes at times in min)
  roll_setpoint_deg: 2.5
  roll_changes_min: []
  roll_changes_deg: []
  pitch_setpoint_deg: -5.0
  pitch_changes_min: []
  pitch_changes_deg: []
  yaw_setpoint_deg: 5.0
  yaw_changes_min: []
  yaw_changes_deg: []
  # fault schedules per wheel: rows [onset_min, removal_min, value]
  w1_vbus_faults: []
  w1_current_faults: []
  w2_vbus_faults: []
  w2_current_faults: []
  w3_vbus_faults: []
  w3_current_faults: []
  w4_vbus_faults: []
  w4_current_faults: []
  # recovery (Reconfiguration): declarations rows [onset_min, removal_min, wheel]
  recovery: true
  declarations: []
  capability: [0.0, 0.0, 0.0, 0.0]   # identified capability per wheel (0: take it out)
  restore_s: 300.0              # s, flag down this long to restore the wheel [R]
  shortfall_min: 0.05           # V, a wheel's current this far below its command: short [R]
  disturbance_sigma: [5.68e-5, 5.68e-5, 5.68e-5]
  disturbance_bias: [0.0, 0.0, 0.0]
  disturbance_amplitude: [0.0, 0.0, 0.0]
  disturbance_phase: [0.0, 0.0, 0.0]
  orbit_period_s: 5700.0
  sample_s: 6.0                 # FDI sample period, s
  dt: 0.01
  log_s: 6.0
inports:   # the detectors' declarations and identified capabilities (pyramid4_fdi.yaml), added
  # to the scheduled ones (`declarations`, `capability`); zeros where there are no detectors
  flag: {to: [flag_sum.b], value: [0.0, 0.0, 0.0, 0.0]}
  capability: {to: [capability_sum.b], value: [0.0, 0.0, 0.0, 0.0]}
outports:
  angle: body.angle
  rate: body.rate
  error: body.error             # full attitude error rotation vector, rad
  pointing: pointing.pointing   # angle of each body axis from its command, rad
  pointing_lost: pointing.pointing_lost
  momentum: body.momentum
  dump_torque: dump.torque
  setpoint: setpoint.y
  axis_command: pids.command    # PID commands per body axis, V
  command: wheel_command.y      # wheel commands (allocation + accommodation), V
  accommodation: accommodation.command   # the short wheels' torque from the others, V
  short: accommodation.short    # 1 while a wheel's current misses its command
  torque: torque.y              # wheel reaction torques about their axes, N*m
  body_torque: to_body.y        # G*torque, N*m
  command_avg: command_avg.y    # 6-s averaged wheel command, V
  clipped_avg: clipped_avg.y
  torque_avg: torque_avg.y
  wheel_speed: wheel_speed.y
  speed_avg: speed_avg.y        # 6-s mean wheel speeds (tachometer count / 6 s), rad/s
  wheel_current: wheel_current.y
  v_bus: v_bus.y
  i_max: i_max.y
  null_command: nullspace.command    # null-space command, V
  weight: recovery.weight
  lost: recovery.lost
  reconfigured: recovery.reconfigured
blocks:
  setpoint_roll:  {type: SetpointSchedule, params: {initial_deg: $roll_setpoint_deg,
                   times_min: $roll_changes_min, angles_deg: $roll_changes_deg}}
  setpoint_pitch: {type: SetpointSchedule, params: {initial_deg: $pitch_setpoint_deg,
                   times_min: $pitch_changes_min, angles_deg: $pitch_changes_deg}}
  setpoint_yaw:   {type: SetpointSchedule, params: {initial_deg: $yaw_setpoint_deg,
                   times_min: $yaw_changes_min, angles_deg: $yaw_changes_deg}}
  setpoint:       {type: Mux}
  w1: {type: wheel_unit.yaml, params: {omega0: $w1_omega0, temperature_c: $w1_temperature_c,
       period_s: $dt, vbus_faults: $w1_vbus_faults, current_faults: $w1_current_faults}}
  w2: {type: wheel_unit.yaml, params: {omega0: $w2_omega0, temperature_c: $w2_temperature_c,
       period_s: $dt, vbus_faults: $w2_vbus_faults, current_faults: $w2_current_faults}}
  w3: {type: wheel_unit.yaml, params: {omega0: $w3_omega0, temperature_c: $w3_temperature_c,
       period_s: $dt, vbus_faults: $w3_vbus_faults, current_faults: $w3_current_faults}}
  w4: {type: wheel_unit.yaml, params: {omega0: $w4_omega0, temperature_c: $w4_temperature_c,
       period_s: $dt, vbus_faults: $w4_vbus_faults, current_faults: $w4_current_faults}}
  body:           {type: Body3Axis, params: {inertia: $inertia, rate0: $rate0, angle0: $angle0,
                   gyrostat: $gyrostat}}
  sensor:         {type: Sensor}    # ideal attitude sensor (K_s = 1) on the error
  pointing:       {type: PointingError}
  pids:           {type: attitude_pids.yaml, params: {roll_kd: $roll_kd, roll_z1: $roll_z1,
                   roll_z2: $roll_z2, pitch_kd: $pitch_kd, pitch_z1: $pitch_z1,
                   pitch_z2: $pitch_z2, yaw_kd: $yaw_kd, yaw_z1: $yaw_z1, yaw_z2: $yaw_z2,
                   roll_u_limit: $roll_u_limit, pitch_u_limit: $pitch_u_limit,
                   yaw_u_limit: $yaw_u_limit}}
  allocation:     {type: TorqueAllocation, params: {axes: $axes}}
  nullspace:      {type: NullSpaceSteering, params: {axes: $axes, gain: $null_gain,
                   command_max: $null_command_max,
                   speed_ref: [$w1_omega0, $w2_omega0, $w3_omega0, $w4_omega0]}}
  flags:          {type: FlagSchedule, params: {baseline: [0.0, 0.0, 0.0, 0.0],
                   declarations: $declarations}}
  capability:     {type: Constant, params: {value: $capability}}
  flag_sum:       {type: Sum}       # scheduled + detected declarations
  capability_sum: {type: Sum}       # scheduled + identified capabilities
  accommodation:  {type: ShortfallCompensation, params: {axes: $axes, enabled: $recovery,
                   shortfall_min: $shortfall_min, period_s: $dt,
                   temperature_c: [$w1_temperature_c, $w2_temperature_c, $w3_temperature_c,
                                   $w4_temperature_c]}}
  wheel_command:  {type: Sum}       # allocation + accommodation
  recovery:       {type: Reconfiguration, params: {axes: $axes, enabled: $recovery,
                   period_s: $sample_s, restore_s: $restore_s}}
  to_body:        {type: ArrayProjection, params: {axes: $axes}}
  momentum_to_body: {type: ArrayProjection, params: {axes: $axes}}
  disturbance:    {type: Disturbance, params: {sigma: $disturbance_sigma, bias: $disturbance_bias,
                   amplitude: $disturbance_amplitude, phase: $disturbance_phase,
                   orbit_period_s: $orbit_period_s}}
  dump:           {type: ArrayMomentumDump, params: {enabled: $momentum_dump, gain: $dump_gain,
                   torque_max: $dump_torque_max, deadband: $dump_deadband,
                   damping: $dump_damping, lost_damping: $dump_lost_damping,
                   inertia: $inertia, axes: $axes,
                   speed_ref: [$w1_omega0, $w2_omega0, $w3_omega0, $w4_omega0]}}
  external:       {type: Sum}       # disturbance + dumping torque -> body
  command_split:  {type: Demux4}    # wheel commands -> wheels
  # per-wheel vectors
  trim:           {type: Mux4}
  torque:         {type: Mux4}
  wheel_momentum: {type: Mux4}
  wheel_speed:    {type: Mux4}
  wheel_current:  {type: Mux4}
  v_bus:          {type: Mux4}
  i_max:          {type: Mux4}
  # 6-s averages of the wheel commands, of their +-5 V clip and of the reaction torques
  command_int:    {type: Integrator, params: {x0: [0.0, 0.0, 0.0, 0.0]}}
  command_avg:    {type: DiscreteDerivative, params: {period_s: $sample_s, u0: [0.0, 0.0, 0.0, 0.0]}}
  torque_int:     {type: Integrator, params: {x0: [0.0, 0.0, 0.0, 0.0]}}
  torque_avg:     {type: DiscreteDerivative, params: {period_s: $sample_s, u0: [0.0, 0.0, 0.0, 0.0]}}
  speed_int:      {type: Integrator, params: {x0: [0.0, 0.0, 0.0, 0.0]}}
  speed_avg:      {type: DiscreteDerivative, params: {period_s: $sample_s, u0: [0.0, 0.0, 0.0, 0.0]}}
  command_clip:   {type: Saturation, params: {lower: -5.0, upper: 5.0}}
  clipped_int:    {type: Integrator, params: {x0: [0.0, 0.0, 0.0, 0.0]}}
  clipped_avg:    {type: DiscreteDerivative, params: {period_s: $sample_s, u0: [0.0, 0.0, 0.0, 0.0]}}
connections:
  # sensing and control
  - setpoint_roll.angle -> setpoint.a
  - setpoint_pitch.angle -> setpoint.b
  - setpoint_yaw.angle -> setpoint.c
  - setpoint.y -> body.setpoint
  - body.error -> sensor.u
  - sensor.y -> pointing.error_in
  - recovery.lost -> pointing.lost
  - pointing.error -> pids.error
  - body.rate -> pids.rate
  - allocation.axis_trim -> pids.trim
  # allocation and recovery
  - pids.command -> allocation.demand
  - trim.y -> allocation.trim
  - recovery.weight -> allocation.weight
  - nullspace.command -> allocation.null
  - wheel_speed.y -> nullspace.speed
  - recovery.weight -> nullspace.weight
  - flags.flag -> flag_sum.a
  - flag_sum.y -> recovery.flag
  - capability.y -> capability_sum.a
  - capability_sum.y -> recovery.capability
  - allocation.command -> wheel_command.a
  - accommodation.command -> wheel_command.b
  - wheel_command.y -> accommodation.command
  - wheel_current.y -> accommodation.current
  - torque.y -> accommodation.torque
  - trim.y -> accommodation.trim
  - recovery.weight -> accommodation.weight
  - wheel_speed.y -> accommodation.speed
  - wheel_command.y -> command_split.u
  - command_split.a -> w1.command
  - command_split.b -> w2.command
  - command_split.c -> w3.command
  - command_split.d -> w4.command
  # per-wheel vectors
  - w1.trim -> trim.a
  - w2.trim -> trim.b
  - w3.trim -> trim.c
  - w4.trim -> trim.d
  - w1.torque -> torque.a
  - w2.torque -> torque.b
  - w3.torque -> torque.c
  - w4.torque -> torque.d
  - w1.momentum -> wheel_momentum.a
  - w2.momentum -> wheel_momentum.b
  - w3.momentum -> wheel_momentum.c
  - w4.momentum -> wheel_momentum.d
  - w1.speed -> wheel_speed.a
  - w2.speed -> wheel_speed.b
  - w3.speed -> wheel_speed.c
  - w4.speed -> wheel_speed.d
  - w1.current -> wheel_current.a
  - w2.current -> wheel_current.b
  - w3.current -> wheel_current.c
  - w4.current -> wheel_current.d
  - w1.v_bus -> v_bus.a
  - w2.v_bus -> v_bus.b
  - w3.v_bus -> v_bus.c
  - w4.v_bus -> v_bus.d
  - w1.i_max -> i_max.a
  - w2.i_max -> i_max.b
  - w3.i_max -> i_max.c
  - w4.i_max -> i_max.d
  # body
  - torque.y -> to_body.u
  - to_body.y -> body.torque
  - wheel_momentum.y -> momentum_to_body.u
  - momentum_to_body.y -> body.wheel_momentum
  - body.momentum -> dump.momentum
  - body.rate -> dump.rate
  - recovery.lost -> dump.lost
  - disturbance.disturbance -> external.a
  - dump.torque -> external.b
  - external.y -> body.disturbance
  # 6-s averages
  - wheel_command.y -> command_int.u
  - command_int.y -> command_avg.u
  - torque.y -> torque_int.u
  - torque_int.y -> torque_avg.u
  - wheel_speed.y -> speed_int.u
  - speed_int.y -> speed_avg.u
  - wheel_command.y -> command_clip.u
  - command_clip.y -> clipped_int.u
  - clipped_int.y -> clipped_avg.u
simulation: {dt: $dt, duration: 600.0, integrator: rk4, seed: 1}
log:
  every: $log_s
  signals: [body.angle, body.rate, setpoint.y, pids.command, torque.y, command_avg.y,
            torque_avg.y, wheel_speed.y, wheel_current.y, v_bus.y, i_max.y, clipped_avg.y,
            body.error, body.momentum, dump.torque, allocation.command, to_body.y, nullspace.command,
            pointing.pointing, pointing.pointing_lost, recovery.weight, recovery.lost,
            wheel_command.y, accommodation.command, accommodation.short]
