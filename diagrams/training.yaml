# The neural network's training data (thesis section 3.3.2.1, Figures 3.10-3.12): the healthy
# loop of one axis, sampled every 0.1 min. The setpoint goes 0 -> 2 deg at t = 0 and
# -> 6 deg at t = 200 min, 400 min in all. Training input 1 is the PID output (the torque
# command voltage, command_avg: averaged over each 6-s sample), input 2 the wheel output
# (reaction torque, torque_avg). The loop is axis.yaml; choose the axis with `inertia` and
# its PID gains (design-pid: K_d = -60*I; roll 17 / -1020, pitch 15 / -900, yaw 22 / -1320).
schema: 1
diagram: training
description: ATDNN training data, one healthy axis, 0 -> 2 -> 6 deg over 400 min
parameters:
  inertia: 22.0           # kg*m^2 (yaw; Table 2.3: roll 17, pitch 15)
  kd: -1320.0             # PID gain K_d for that axis, V*s/rad
  z1: 0.2                 # PID zero, 1/s
  z2: 0.002               # PID zero, 1/s
  omega0: 25.0            # initial wheel speed, rad/s (Table 2.3: 20-30)
  temperature_c: 23.0     # bearing temperature, degC (the PID's trim follows, axis.yaml)
  rate0: 0.0              # initial body rate, rad/s (Table 2.3: within 1e-4)
  dt: 0.01                # base step, s
blocks:
  axis:
    type: axis.yaml
    params: {inertia: $inertia, kd: $kd, z1: $z1, z2: $z2, omega0: $omega0, temperature_c: $temperature_c,
             rate0: $rate0, dt: $dt, setpoint_deg: 2.0, changes_min: [200.0], changes_deg: [6.0]}
simulation: {dt: $dt, duration: 24000.0, integrator: rk4, seed: 1}   # 400 min
log:
  every: 6.0              # 0.1 min
  signals: [axis/command_avg.y, axis/torque_avg.y, axis/body.angle, axis/setpoint.angle,
            axis/pid.command, axis/wheel.speed]
