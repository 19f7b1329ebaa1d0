# The three-axis attitude control system (thesis Figure 2.5, section 2.3): one PID and one
# high-fidelity reaction wheel (wheel.yaml) per axis, driving the body with its three wheels
# (Body3Axis: a gyrostat, I dw/dt = tau_w + tau_ext - w x (I w + h_w), quaternion attitude,
# inertia diag(17, 15, 22) kg*m^2, Table 2.3; gyrostat: false gives the thesis's revised
# eq 2.27 with small-angle kinematics), with an external disturbance on each axis (eq 2.34's
# Gaussian, plus an optional constant and orbital-period part), momentum dumping
# (MomentumDump, magnetorquer-style, switchable) and a bus-voltage / current-limit fault
# schedule per wheel (section 4). Vectors are ordered [roll, pitch, yaw] (x, y, z).
# Each PID reads its axis of the body's attitude error (error quaternion, shortest rotation;
# setpoint - angle for small angles) and starts at its wheel's friction trim (computed by
# the wheel from its initial speed and bearing temperature).
# The FDI signals of each axis (PID command voltage and reaction torque) are averaged over
# each 0.1-min sample (Integrator + DiscreteDerivative at sample_s), as in axis.yaml.
# Used as a subsystem by patterns/F1.yaml and patterns/F2.yaml (schedules are parameters).
schema: 1
diagram: acs
description: three-axis ACS, three PIDs and three high-fidelity wheels (Figure 2.5)
parameters:
  inertia: [17.0, 15.0, 22.0]   # principal moments, kg*m^2 (Table 2.3)
  rate0: [0.0, 0.0, 0.0]        # initial body rates, rad/s (Table 2.3: within +-1e-4)
  angle0: [0.0, 0.0, 0.0]       # initial roll, pitch, yaw, rad
  gyrostat: true                # false: the thesis's eq 2.27 body (side-by-side runs)
  # initial wheel speeds, rad/s (Table 2.3: 20-30; any sign), and bearing temperatures, degC;
  # each PID's friction trim follows from its wheel's (wheel.yaml trim outport)
  roll_omega0: 25.0
  pitch_omega0: 25.0
  yaw_omega0: 25.0
  roll_temperature_c: 23.0
  pitch_temperature_c: 23.0
  yaw_temperature_c: 23.0
  # momentum dumping (MomentumDump), per axis:
  #   tau = clip(-gain*deadzone(H - J*omega0, deadband) - damping*inertia*rate, +-torque_max)
  # (the rate term stops the drift of a body whose wheel cannot follow its command)
  momentum_dump: true
  dump_gain: 5.0e-3             # 1/s
  dump_torque_max: 5.0e-4       # N*m per axis
  dump_deadband: 0.1            # N*m*s per axis
  dump_damping: 0.03            # 1/s (0: no rate damping)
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
  disturbance_bias: [0.0, 0.0, 0.0]        # constant external torque, N*m per axis
  disturbance_amplitude: [0.0, 0.0, 0.0]   # orbital-period sinusoid amplitude, N*m per axis
  disturbance_phase: [0.0, 0.0, 0.0]       # its phase, rad
  orbit_period_s: 5700.0                   # orbital period, s
  sample_s: 6.0                 # FDI sample period (0.1 min), s
  dt: 0.01                      # base step, s
  log_s: 6.0                    # logging period, s
outports:
  angle: body.angle             # [roll, pitch, yaw] (3-2-1 Euler angles), rad
  rate: body.rate
  error: body.error             # attitude error rotation vector, rad
  momentum: body.momentum       # total angular momentum I*w + h_w, body axes, N*m*s
  dump_torque: dump.torque      # momentum-dumping torque, N*m
  setpoint: setpoint.y
  command: command.y            # PID command voltages, V
  torque: torque.y              # wheel reaction torques, N*m
  command_avg: command_avg.y    # 6-s averaged command, V
  clipped_avg: clipped_avg.y    # 6-s average of the command clipped to the wheel's +-5 V, V
  torque_avg: torque_avg.y      # 6-s averaged reaction torque, N*m
  wheel_speed: wheel_speed.y    # rad/s
  speed_avg: speed_avg.y        # 6-s mean wheel speed (tachometer count / 6 s), rad/s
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
  pid_roll:       {type: PID, params: {kd: $roll_kd, z1: $roll_z1, z2: $roll_z2}}
  pid_pitch:      {type: PID, params: {kd: $pitch_kd, z1: $pitch_z1, z2: $pitch_z2}}
  pid_yaw:        {type: PID, params: {kd: $yaw_kd, z1: $yaw_z1, z2: $yaw_z2}}
  wheel_roll:     {type: wheel.yaml, params: {omega0: $roll_omega0,
                   temperature_c: $roll_temperature_c, period_s: $dt}}
  wheel_pitch:    {type: wheel.yaml, params: {omega0: $pitch_omega0,
                   temperature_c: $pitch_temperature_c, period_s: $dt}}
  wheel_yaw:      {type: wheel.yaml, params: {omega0: $yaw_omega0,
                   temperature_c: $yaw_temperature_c, period_s: $dt}}
  body:           {type: Body3Axis, params: {inertia: $inertia, rate0: $rate0, angle0: $angle0,
                   gyrostat: $gyrostat}}
  sensor:         {type: Sensor}    # ideal attitude sensor (K_s = 1) on the error
  disturbance:    {type: Disturbance, params: {sigma: $disturbance_sigma, bias: $disturbance_bias,
                   amplitude: $disturbance_amplitude, phase: $disturbance_phase,
                   orbit_period_s: $orbit_period_s}}
  dump:           {type: MomentumDump, params: {enabled: $momentum_dump, gain: $dump_gain,
                   torque_max: $dump_torque_max, deadband: $dump_deadband,
                   damping: $dump_damping, inertia: $inertia,
                   speed_ref: [$roll_omega0, $pitch_omega0, $yaw_omega0]}}
  external:       {type: Sum}       # disturbance + dumping torque -> body
  error_split:    {type: Demux}     # measured attitude errors -> per-axis PIDs
  rate_split:     {type: Demux}     # measured rates -> per-axis PIDs
  torque:         {type: Mux}       # wheel reaction torques -> body
  wheel_momentum: {type: Mux}       # wheel momenta -> body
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
  # the wheels' 6-s mean speeds (a tachometer count: the integral of the speed over the
  # sample / sample_s), read by the physics observer's viscous term
  speed_int:      {type: Integrator, params: {x0: [0.0, 0.0, 0.0]}}
  speed_avg:      {type: DiscreteDerivative, params: {period_s: $sample_s, u0: [0.0, 0.0, 0.0]}}
  # the command as the wheels' +-5 V clip passes it, averaged the same way (read by the
  # linear wheel model: the clip of an average is not the average of the clipped command)
  command_clip:   {type: Saturation, params: {lower: -5.0, upper: 5.0}}
  clipped_int:    {type: Integrator, params: {x0: [0.0, 0.0, 0.0]}}
  clipped_avg:    {type: DiscreteDerivative, params: {period_s: $sample_s, u0: [0.0, 0.0, 0.0]}}
connections:
  # sensing
  - setpoint.y -> body.setpoint
  - body.error -> sensor.u
  - sensor.y -> error_split.u
  - body.rate -> rate_split.u
  # roll loop
  - error_split.x -> pid_roll.error
  - rate_split.x -> pid_roll.rate
  - wheel_roll.trim -> pid_roll.trim
  - pid_roll.command -> wheel_roll.command
  - faults_roll.v_bus -> wheel_roll.v_bus
  - faults_roll.i_max -> wheel_roll.i_max
  # pitch loop
  - error_split.y -> pid_pitch.error
  - rate_split.y -> pid_pitch.rate
  - wheel_pitch.trim -> pid_pitch.trim
  - pid_pitch.command -> wheel_pitch.command
  - faults_pitch.v_bus -> wheel_pitch.v_bus
  - faults_pitch.i_max -> wheel_pitch.i_max
  # yaw loop
  - error_split.z -> pid_yaw.error
  - rate_split.z -> pid_yaw.rate
  - wheel_yaw.trim -> pid_yaw.trim
  - pid_yaw.command -> wheel_yaw.command
  - faults_yaw.v_bus -> wheel_yaw.v_bus
  - faults_yaw.i_max -> wheel_yaw.i_max
  # body
  - wheel_roll.torque -> torque.a
  - wheel_pitch.torque -> torque.b
  - wheel_yaw.torque -> torque.c
  - torque.y -> body.torque
  - wheel_roll.momentum -> wheel_momentum.a
  - wheel_pitch.momentum -> wheel_momentum.b
  - wheel_yaw.momentum -> wheel_momentum.c
  - wheel_momentum.y -> body.wheel_momentum
  - body.momentum -> dump.momentum
  - body.rate -> dump.rate
  - disturbance.disturbance -> external.a
  - dump.torque -> external.b
  - external.y -> body.disturbance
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
  - wheel_speed.y -> speed_int.u
  - speed_int.y -> speed_avg.u
  - command.y -> command_clip.u
  - command_clip.y -> clipped_int.u
  - clipped_int.y -> clipped_avg.u
simulation: {dt: $dt, duration: 600.0, integrator: rk4, seed: 1}
log:
  every: $log_s
  signals: [body.angle, body.rate, setpoint.y, command.y, torque.y, command_avg.y, torque_avg.y,
            wheel_speed.y, wheel_current.y, v_bus.y, i_max.y, clipped_avg.y, body.error,
            body.momentum, dump.torque]
