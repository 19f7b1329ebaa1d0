# One closed attitude loop (thesis Figure 2.2): setpoint -> PID -> reaction wheel -> body,
# ideal sensor (eq 2.7), Gaussian external disturbance (eq 2.34), fault schedule on the
# wheel's bus voltage and current limit. The FDI signals (torque command voltage and
# reaction torque) are also averaged over each 0.1-min sample (integral + difference), so
# the 143 Hz ripple does not alias into the 6-s samples.
schema: 1
diagram: axis
description: single-axis attitude loop with the high-fidelity wheel
parameters:
  inertia: 22.0         # kg*m^2 (yaw, Table 2.3)
  setpoint_deg: 5.0     # setpoint commanded from t = 0 (a step from the initial 0), deg
  changes_min: []       # later setpoint changes: times, min (e.g. [200])
  changes_deg: []       #   and the setpoints from those times on, deg (e.g. [6])
  vbus_faults: []       # bus-voltage faults, rows [onset_min, removal_min, V] (nominal 8 V)
  current_faults: []    # current-limit faults, rows [onset_min, removal_min, A] (nominal 1 A)
  omega0: 25.0          # initial wheel speed, rad/s (Table 2.3: 20-30; any sign)
  temperature_c: 23.0   # bearing temperature, degC (Table 2.3)
  # The PID starts at the friction trim, the steady command that holds the wheel at omega0:
  # (tau_v(T)*omega0 + tau_c*sgn omega0)/(k_t*G_d), 2.10526 V at 25 rad/s and 23 degC, computed
  # by the wheel (wheel.yaml's trim outport, block FrictionTrim) from omega0 and temperature_c.
  rate0: 0.0            # initial body rate, rad/s (Table 2.3: within 1e-4)
  kd: -1320.0           # PID gain K_d, V*s/rad (acsflow design-pid; -60*I)
  z1: 0.2               # PID zero, 1/s
  z2: 0.002             # PID zero, 1/s
  sample_s: 6.0         # FDI sample period (0.1 min), s
  dt: 0.01              # base step, s
  log_s: 6.0            # logging period, s (0.1 for step-response checks)
outports:               # when used as a subsystem (diagrams/fdi/axis.yaml)
  angle: body.angle
  setpoint: setpoint.angle
  command_avg: command_avg.y
  clipped_avg: clipped_avg.y
  torque_avg: torque_avg.y
  speed_avg: speed_avg.y        # 6-s mean wheel speed (tachometer count / 6 s), rad/s
  wheel_speed: wheel.speed
blocks:
  setpoint:    {type: SetpointSchedule,
                params: {initial_deg: $setpoint_deg, times_min: $changes_min, angles_deg: $changes_deg}}
  faults:      {type: FaultSchedule, params: {vbus_faults: $vbus_faults, current_faults: $current_faults}}
  error:       {type: Sum, params: {sign_a: 1.0, sign_b: -1.0}}   # setpoint - measured angle
  pid:         {type: PID, params: {kd: $kd, z1: $z1, z2: $z2}}
  wheel:       {type: wheel.yaml, params: {omega0: $omega0, temperature_c: $temperature_c,
                                           period_s: $dt}}
  body:        {type: Body1Axis, params: {inertia: $inertia, rate0: $rate0}}
  sensor:      {type: Sensor}
  disturbance: {type: Disturbance}
  command_int: {type: Integrator}
  command_avg: {type: DiscreteDerivative, params: {period_s: $sample_s}}
  torque_int:  {type: Integrator}
  torque_avg:  {type: DiscreteDerivative, params: {period_s: $sample_s}}
  speed_int:   {type: Integrator}   # the wheel's 6-s mean speed (tachometer)
  speed_avg:   {type: DiscreteDerivative, params: {period_s: $sample_s}}
  # the command as the wheel's +-5 V clip passes it, averaged the same way (the linear
  # wheel model reads it: the clip of an average is not the average of the clipped command)
  command_clip: {type: Saturation, params: {lower: -5.0, upper: 5.0}}
  clipped_int: {type: Integrator}
  clipped_avg: {type: DiscreteDerivative, params: {period_s: $sample_s}}
connections:
  - setpoint.angle -> error.a
  - body.angle -> sensor.u
  - sensor.y -> error.b
  - error.y -> pid.error
  - body.rate -> pid.rate
  - wheel.trim -> pid.trim
  - pid.command -> wheel.command
  - faults.v_bus -> wheel.v_bus
  - faults.i_max -> wheel.i_max
  - wheel.torque -> body.torque
  - disturbance.disturbance -> body.disturbance
  - pid.command -> command_int.u
  - command_int.y -> command_avg.u
  - wheel.torque -> torque_int.u
  - torque_int.y -> torque_avg.u
  - wheel.speed -> speed_int.u
  - speed_int.y -> speed_avg.u
  - pid.command -> command_clip.u
  - command_clip.y -> clipped_int.u
  - clipped_int.y -> clipped_avg.u
simulation: {dt: $dt, duration: 600.0, integrator: rk4, seed: 1}
log:
  every: $log_s
  signals: [body.angle, body.rate, setpoint.angle, pid.command, wheel.torque, wheel.speed,
            wheel.current, faults.v_bus, faults.i_max, command_avg.y, torque_avg.y,
            clipped_avg.y]
