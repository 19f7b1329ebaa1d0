# Three orthogonal wheels plus one skewed (acs_array4.yaml): wheels 1-3 along x, y, z and
# wheel 4 along the diagonal (1, 1, 1)/sqrt(3) [R] (equal share on every axis; it can stand
# in for any one of the three). Null space: (-1, -1, -1, sqrt 3)/2. Every acs_array4.yaml
# parameter is acs.NAME here (`--set acs.w3_current_faults='[[10, 110, 0.15]]'`).
schema: 1
diagram: ortho_skew4
description: three-axis ACS on 3 orthogonal wheels + 1 skewed
blocks:
  acs:
    type: acs_array4.yaml
    params:
      axes: [[1.0, 0.0, 0.0, 0.5773502691896258],
             [0.0, 1.0, 0.0, 0.5773502691896258],
             [0.0, 0.0, 1.0, 0.5773502691896258]]
      # V [R] (attitude_pids.yaml): A = G^T (I - J/6), max |A_ij| = 5/6 (wheels 1-3);
      # |G*t|_j = 2.105*(1 + 1/sqrt 3) = 3.321, + (5 - 2.105)*6/5 = 6.794
      roll_u_limit: 6.794
      pitch_u_limit: 6.794
      yaw_u_limit: 6.794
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
