# A richer training set than the thesis's (beyond section 3.3.2.1): the healthy loop of one
# axis across the operating envelope of Table 2.3, so the observer cannot mistake a change
# of operating point for a fault. Setpoint steps up and down (2.5-7.5 deg) with 100-min
# steady segments; `acsflow fdi train --data envelope` runs it for several initial wheel
# speeds (20-30 rad/s) and bearing temperatures, each with its friction trim.
schema: 1
diagram: training_envelope
description: ATDNN training data across the envelope, one healthy axis, 600 min
parameters:
  inertia: 22.0           # kg*m^2 (yaw; roll 17, pitch 15)
  kd: -1320.0             # PID gain K_d for that axis, V*s/rad (-60*I)
  omega0: 25.0            # initial wheel speed, rad/s
  temperature_c: 23.0     # bearing temperature, degC (the PID's trim follows, axis.yaml)
  dt: 0.01                # base step, s
blocks:
  axis:
    type: axis.yaml
    params: {inertia: $inertia, kd: $kd, omega0: $omega0, temperature_c: $temperature_c, dt: $dt,
             setpoint_deg: 3.0,
             changes_min: [100.0, 200.0, 300.0, 400.0, 500.0],
             changes_deg: [6.0, 4.0, 7.5, 2.5, 5.0]}
simulation: {dt: $dt, duration: 36000.0, integrator: rk4, seed: 11}   # 600 min
log:
  every: 6.0              # 0.1 min
  signals: [axis/command_avg.y, axis/torque_avg.y, axis/setpoint.angle, axis/body.angle,
            axis/wheel.speed]
