# The three-axis attitude control system (thesis Figure 2.5, section 2.3): one PID and one
# high-fidelity reaction wheel (wheel.yaml) per axis, driving the coupled rigid body of the
# revised eq 2.27 (Body3Axis, inertia diag(17, 15, 22) kg*m^2, Table 2.3), with a Gaussian
# external disturbance on each axis (eq 2.34) and a bus-voltage / current-limit fault
# schedule per wheel (section 4). Vectors are ordered [roll, pitch, yaw] (x, y, z).
# The FDI signals of each axis (PID command voltage and reaction torque) are averaged over
# each 0.1-min sample (Integrator + DiscreteDerivative at sample_s), as in axis.yaml.
# Used as a subsystem by patterns/F1.yaml and patterns/F2.yaml (schedules are parameters).
schema: 1
diagram: acs
description: three-axis ACS, three PIDs and three high-fidelity wheels (Figure 2.5)
parameters:
  inertia: [17.0, 15.0, 22.0]   # principal moments, kg*m^2 (Table 2.3)
  rate0: [0.0, 0.0, 0.0]        # initial body rates, rad/s (Table 2.3: within +-1e-4)
  omega0: 25.0                  # initial speed of each wheel, rad/s (Table 2.3: 20-30)
  # friction trim (PID u0): trim_v = (tau_v*omega0 + tau_c)/(k_t*G_d) with
  # tau_v = 3.84e-4 N*m*s (eq 2.21, 23 degC), tau_c = 0.002 N*m, k_t*G_d = 0.00551 N*m/V:
  # 2.105 V at 25 rad/s (1.757 V at 20, 2.454 V at 30). Recompute it with omega0.
  trim_v: 2.105
  # PID gains per axis (acsflow design-pid --write): K_d = -60*I, z_c1 = 0.2, z_c2 = 0.002
  roll_kd: -1020.0              # V*s/rad
  roll_z1: 0.2                  # 1/s
  roll_z2: 0.002                # 1/s
  pitch_kd: -900.0
  pitch_z1: 0.2
  pitch_z2: 0.002
  yaw_kd: -1320.0
  yaw_z1: 0.2
  yaw_z2: 0.002
  # setpoint schedules: setpoint from t = 0, then changes at times (min) to angles (deg)
  roll_setpoint_deg: 2.5
  roll_changes_min: []
  roll_changes_deg: []
  pitch_setpoint_deg: -5.0
  pitch_changes_min: []
  pitch_changes_deg: []
  yaw_setpoint_deg: 5.0
  yaw_changes_min: []
  yaw_changes_deg: []
  # fault schedules per wheel: rows [onset_min, removal_min, value] (V_bus nominal 8 V,
  # current limit nominal 1 A); [] = healthy
  roll_vbus_faults: []
  roll_current_faults: []
  pitch_vbus_faults: []
  pitch_current_faults: []
  yaw_vbus_faults: []
  yaw_current_faults: []
  disturbance_sigma: [5.68e-5, 5.68e-5, 5.68e-5]   # N*m per axis (eq 2.34)
  sample_s: 6.0                 # FDI sample period (0.1 min), s
  dt: 0.01                      # base step, s
  log_s: 6.0                    # logging period, s
outports:
  angle: body.angle             # [roll, pitch, yaw], rad
  rate: body.rate
  setpoint: setpoint.y
  command: command.y            # PID command voltages, V
  torque: torque.y              # wheel reaction torques, N*m
  command_avg: command_avg.y    # 6-s averaged command, V
  clipped_avg: clipped_avg.y    # 6-s average of the command clipped to the wheel's +-5 V, V
  torque_avg: torque_avg.y      # 6-s averaged reaction torque, N*m
  wheel_speed: wheel_speed.y    # rad/s
  wheel_current: wheel_current.y
  v_bus: v_bus.y
  i_max: i_max.y
blocks:
  setpoint_roll:  {type: SetpointSchedule, params: {initial_deg: $roll_setpoint_deg,
                   times_min: $roll_changes_min, angles_deg: $roll_changes_deg}}
  setpoint_pitch: {type: SetpointSchedule, params: {initial_deg: $pitch_setpoint_deg,
                   times_min: $pitch_changes_min, angles_deg: $pitch_changes_deg}}
  setpoint_yaw:   {type: SetpointSchedule, params: {initial_deg: $yaw_setpoint_deg,
                   times_min: $yaw_changes_min, angles_deg: $yaw_changes_deg}}
  faults_roll:    {type: FaultSchedule,
                   params: {vbus_faults: $roll_vbus_faults, current_faults: $roll_current_faults}}
  faults_pitch:   {type: FaultSchedule,
                   params: {vbus_faults: $pitch_vbus_faults, current_faults: $pitch_current_faults}}
  faults_yaw:     {type: FaultSchedule,
                   params: {vbus_faults: $yaw_vbus_faults, current_faults: $yaw_current_faults}}
  pid_roll:       {type: PID, params: {kd: $roll_kd, z1: $roll_z1, z2: $roll_z2, u0: $trim_v}}
  pid_pitch:      {type: PID, params: {kd: $pitch_kd, z1: $pitch_z1, z2: $pitch_z2, u0: $trim_v}}
  pid_yaw:        {type: PID, params: {kd: $yaw_kd, z1: $yaw_z1, z2: $yaw_z2, u0: $trim_v}}
  wheel_roll:     {type: wheel.yaml, params: {omega0: $omega0, period_s: $dt}}
  wheel_pitch:    {type: wheel.yaml, params: {omega0: $omega0, period_s: $dt}}
  wheel_yaw:      {type: wheel.yaml, params: {omega0: $omega0, period_s: $dt}}
  body:           {type: Body3Axis, params: {inertia: $inertia, rate0: $rate0}}
  sensor:         {type: Sensor}
  disturbance:    {type: Disturbance, params: {sigma: $disturbance_sigma}}
  angle_split:    {type: Demux}     # measured angles -> per-axis PIDs
  rate_split:     {type: Demux}     # measured rates -> per-axis PIDs
  torque:         {type: Mux}       # wheel reaction torques -> body
  # logged / averaged vectors
  setpoint:       {type: Mux}
  command:        {type: Mux}
  wheel_speed:    {type: Mux}
  wheel_current:  {type: Mux}
  v_bus:          {type: Mux}
  i_max:          {type: Mux}
  command_int:    {type: Integrator, params: {x0: [0.0, 0.0, 0.0]}}
  command_avg:    {type: DiscreteDerivative, params: {period_s: $sample_s, u0: [0.0, 0.0, 0.0]}}
  torque_int:     {type: Integrator, params: {x0: [0.0, 0.0, 0.0]}}
  torque_avg:     {type: DiscreteDerivative, params: {period_s: $sample_s, u0: [0.0, 0.0, 0.0]}}
  # the command as the wheels' +-5 V clip passes it, averaged the same way (read by the
  # linear wheel model: the clip of an average is not the average of the clipped command)
  command_clip:   {type: Saturation, params: {lower: -5.0, upper: 5.0}}
  clipped_int:    {type: Integrator, params: {x0: [0.0, 0.0, 0.0]}}
  clipped_avg:    {type: DiscreteDerivative, params: {period_s: $sample_s, u0: [0.0, 0.0, 0.0]}}
connections:
  # sensing
  - body.angle -> sensor.u
  - sensor.y -> angle_split.u
  - body.rate -> rate_split.u
  # roll loop
  - setpoint_roll.angle -> pid_roll.setpoint
  - angle_split.x -> pid_roll.angle
  - rate_split.x -> pid_roll.rate
  - pid_roll.command -> wheel_roll.command
  - faults_roll.v_bus -> wheel_roll.v_bus
  - faults_roll.i_max -> wheel_roll.i_max
  # pitch loop
  - setpoint_pitch.angle -> pid_pitch.setpoint
  - angle_split.y -> pid_pitch.angle
  - rate_split.y -> pid_pitch.rate
  - pid_pitch.command -> wheel_pitch.command
  - faults_pitch.v_bus -> wheel_pitch.v_bus
  - faults_pitch.i_max -> wheel_pitch.i_max
  # yaw loop
  - setpoint_yaw.angle -> pid_yaw.setpoint
  - angle_split.z -> pid_yaw.angle
  - rate_split.z -> pid_yaw.rate
  - pid_yaw.command -> wheel_yaw.command
  - faults_yaw.v_bus -> wheel_yaw.v_bus
  - faults_yaw.i_max -> wheel_yaw.i_max
  # body
  - wheel_roll.torque -> torque.a
  - wheel_pitch.torque -> torque.b
  - wheel_yaw.torque -> torque.c
  - torque.y -> body.torque
  - disturbance.disturbance -> body.disturbance
  # per-axis vectors for logging and the 6-s averages
  - setpoint_roll.angle -> setpoint.a
  - setpoint_pitch.angle -> setpoint.b
  - setpoint_yaw.angle -> setpoint.c
  - pid_roll.command -> command.a
  - pid_pitch.command -> command.b
  - pid_yaw.command -> command.c
  - wheel_roll.speed -> wheel_speed.a
  - wheel_pitch.speed -> wheel_speed.b
  - wheel_yaw.speed -> wheel_speed.c
  - wheel_roll.current -> wheel_current.a
  - wheel_pitch.current -> wheel_current.b
  - wheel_yaw.current -> wheel_current.c
  - faults_roll.v_bus -> v_bus.a
  - faults_pitch.v_bus -> v_bus.b
  - faults_yaw.v_bus -> v_bus.c
  - faults_roll.i_max -> i_max.a
  - faults_pitch.i_max -> i_max.b
  - faults_yaw.i_max -> i_max.c
  - command.y -> command_int.u
  - command_int.y -> command_avg.u
  - torque.y -> torque_int.u
  - torque_int.y -> torque_avg.u
  - command.y -> command_clip.u
  - command_clip.y -> clipped_int.u
  - clipped_int.y -> clipped_avg.u
simulation: {dt: $dt, duration: 600.0, integrator: rk4, seed: 1}
log:
  every: $log_s
  signals: [body.angle, body.rate, setpoint.y, command.y, torque.y, command_avg.y, torque_avg.y,
            wheel_speed.y, wheel_current.y, v_bus.y, i_max.y, clipped_avg.y]
