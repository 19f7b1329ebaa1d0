# The 4-wheel pyramid (acs_array4.yaml with its default geometry, named): spin axes at
# azimuths 45, 135, 225, 315 deg and elevation atan(1/sqrt 2) = 35.26 deg [R], i.e. along
# the cube's diagonals, g_i = (+-1, +-1, 1)/sqrt(3); G*G^T = 4/3*I. Every acs_array4.yaml
# parameter is acs.NAME here (`--set acs.w2_vbus_faults='[[5, 11, 0]]'`: from 5 min, removal
# after the 10-min run).
schema: 1
diagram: pyramid4
description: three-axis ACS on a 4-wheel pyramid
blocks:
  acs:
    type: acs_array4.yaml
    params:
      axes: [[0.5773502691896258, -0.5773502691896258, -0.5773502691896258, 0.5773502691896258],
             [0.5773502691896258, 0.5773502691896258, -0.5773502691896258, -0.5773502691896258],
             [0.5773502691896258, 0.5773502691896258, 0.5773502691896258, 0.5773502691896258]]
      roll_u_limit: 6.685    # V [R] (attitude_pids.yaml): (5 - 2.105)/0.433
      pitch_u_limit: 6.685
      yaw_u_limit: 11.547    # 4*2.105/sqrt(3) + (5 - 2.105)/0.433
  no_fdi: {type: Constant, params: {value: [0.0, 0.0, 0.0, 0.0]}}   # no detectors here
connections:
  - no_fdi.y -> acs.flag
  - no_fdi.y -> acs.capability
simulation: {dt: 0.01, duration: 600.0, integrator: rk4, seed: 1}
log:
  every: 6.0
  signals: [acs.angle, acs.rate, acs.setpoint, acs.error, acs.pointing, acs.pointing_lost,
            acs.axis_command, acs.command, acs.torque, acs.body_torque, acs.command_avg,
            acs.clipped_avg, acs.torque_avg, acs.wheel_speed, acs.wheel_current, acs.v_bus,
            acs.i_max, acs.momentum, acs.dump_torque, acs.null_command, acs.weight, acs.lost]
