# One healthy or faulty axis anywhere in the operating envelope (fdi/scenarios/envelope.yaml): the
# loop of ../axis.yaml (setpoint schedule, PID, wheel, body, ideal sensor, the 6-s averages)
# with the external disturbance's constant and orbital parts and sigma exposed, and one-axis
# momentum dumping (MomentumDump on H = I*rate + J*Omega; without it a sustained 1e-4 N*m
# torque takes the wheel to its top speed in under an hour). Plant only: the envelope
# studies (fdi/studies/envelope_runs.py) compute every detector's residual from its logged 6-s
# signals; diagrams/fdi/envelope_check.yaml runs the physics detector in the loop. E.g.
#   acsflow run diagrams/fdi/envelope_axis.yaml --set disturbance_bias=1e-4 --set omega0=-40
# [R] the one-axis dump sees the axis's own momentum only (the three-axis one: acs.yaml).
schema: 1
diagram: envelope_axis
description: one axis in the operating envelope, with momentum dumping (plant only)
parameters:
  inertia: 22.0         # kg*m^2 (yaw; roll 17, pitch 15)
  kd: -1320.0           # PID gain K_d, V*s/rad (-60*I)
  z1: 0.2               # PID zero, 1/s
  z2: 0.002             # PID zero, 1/s
  setpoint_deg: 5.0     # setpoint from t = 0 (a step from 0), deg
  changes_min: []       # later setpoint changes: times, min
  changes_deg: []       #   and the setpoints from then on, deg
  vbus_faults: []       # bus-voltage fault rows [onset_min, removal_min, V]
  current_faults: []    # current-limit fault rows [onset_min, removal_min, A]
  omega0: 25.0          # initial wheel speed, rad/s (envelope: +-5..60); the dump's reference
  temperature_c: 23.0   # bearing temperature, degC
  rate0: 0.0            # initial body rate, rad/s
  disturbance_sigma: 5.68e-5     # N*m (eq 2.34; envelope up to 2x)
  disturbance_bias: 0.0          # constant external torque, N*m (envelope +-1e-4)
  disturbance_amplitude: 0.0     # orbital-period sinusoid amplitude, N*m
  disturbance_phase: 0.0         # its phase, rad
  momentum_dump: true
  dump_damping: 0.03             # 1/s, MomentumDump's rate damping (0: off)
  sample_s: 6.0         # FDI sample period, s
  dt: 0.01              # base step, s
outports:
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
  error:       {type: Sum, params: {sign_a: 1.0, sign_b: -1.0}}
  pid:         {type: PID, params: {kd: $kd, z1: $z1, z2: $z2}}
  wheel:       {type: ../wheel.yaml, params: {omega0: $omega0, temperature_c: $temperature_c,
                                              period_s: $dt}}
  body:        {type: Body1Axis, params: {inertia: $inertia, rate0: $rate0}}
  sensor:      {type: Sensor}
  disturbance: {type: Disturbance, params: {sigma: $disturbance_sigma, bias: $disturbance_bias,
                amplitude: $disturbance_amplitude, phase: $disturbance_phase}}
  # one-axis momentum H = I*rate + J*Omega and rate, into MomentumDump's first axis
  body_momentum: {type: Gain, params: {k: $inertia}}
  to_momentum: {type: Gain, params: {k: "1 N*m*s^2/rad"}}   # units only: I*rate in N*m*s
  momentum:    {type: Sum}
  zero:        {type: Constant, params: {value: 0.0}}
  momentum3:   {type: Mux}
  rate3:       {type: Mux}
  dump:        {type: MomentumDump, params: {enabled: $momentum_dump, damping: $dump_damping,
                speed_ref: [$omega0, $omega0, $omega0],
                inertia: [$inertia, $inertia, $inertia]}}
  dump_axis:   {type: Demux}
  external:    {type: Sum}
  command_int: {type: Integrator}
  command_avg: {type: DiscreteDerivative, params: {period_s: $sample_s}}
  torque_int:  {type: Integrator}
  torque_avg:  {type: DiscreteDerivative, params: {period_s: $sample_s}}
  speed_int:   {type: Integrator}   # the wheel's 6-s mean speed (tachometer)
  speed_avg:   {type: DiscreteDerivative, params: {period_s: $sample_s}}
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
  - body.rate -> body_momentum.u
  - body_momentum.y -> to_momentum.u
  - to_momentum.y -> momentum.a
  - wheel.momentum -> momentum.b
  - momentum.y -> momentum3.a
  - zero.y -> momentum3.b
  - zero.y -> momentum3.c
  - momentum3.y -> dump.momentum
  - body.rate -> rate3.a
  - zero.y -> rate3.b
  - zero.y -> rate3.c
  - rate3.y -> dump.rate
  - dump.torque -> dump_axis.u
  - disturbance.disturbance -> external.a
  - dump_axis.x -> external.b
  - external.y -> body.disturbance
  - pid.command -> command_int.u
  - command_int.y -> command_avg.u
  - wheel.torque -> torque_int.u
  - torque_int.y -> torque_avg.u
  - wheel.speed -> speed_int.u
  - speed_int.y -> speed_avg.u
  - pid.command -> command_clip.u
  - command_clip.y -> clipped_int.u
  - clipped_int.y -> clipped_avg.u
simulation: {dt: $dt, duration: 12000.0, integrator: rk4, seed: 1}   # 200 min
log:
  every: 6.0
  signals: [body.angle, setpoint.angle, command_avg.y, clipped_avg.y, torque_avg.y,
            wheel.speed, wheel.current, faults.v_bus, faults.i_max, dump.torque]
