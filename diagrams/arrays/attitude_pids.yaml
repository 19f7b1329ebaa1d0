# The three attitude PIDs of the thesis (blocks/control.py PID, derivative on the measured
# rate), one per body axis, as a subsystem of the array diagrams. Each reads its axis of the
# attitude error (PointingError: the full error, or without the lost axis), of the body rate
# and of the axis trim G*t (TorqueAllocation.axis_trim), and outputs a command voltage per
# axis; TorqueAllocation maps it to the wheels (blocks/array_allocation.py, [R]).
# u_limit: the command level per axis beyond which the integral stops (anti-windup). With
# one wheel per axis it is the wheel's 5 V; on another array, [R], the axis level at which
# the first wheel reaches its 5 V under a demand on that axis alone, all wheels at their
# 25-rad/s trims: |G*t|_j + (5 - t)/max_i |A_ij| (the values are in each array diagram).
schema: 1
diagram: attitude_pids
description: three PIDs, one per body axis, on the error quaternion
parameters:
  roll_kd: -1020.0    # V*s/rad (acsflow design-pid: K_d = -60*I)
  roll_z1: 0.2        # 1/s
  roll_z2: 0.002      # 1/s
  pitch_kd: -900.0
  pitch_z1: 0.2
  pitch_z2: 0.002
  yaw_kd: -1320.0
  yaw_z1: 0.2
  yaw_z2: 0.002
  roll_u_limit: 5.0   # V (anti-windup level)
  pitch_u_limit: 5.0
  yaw_u_limit: 5.0
inports:
  error: {to: [error_split.u], value: [0.0, 0.0, 0.0]}   # rad
  rate: {to: [rate_split.u], value: [0.0, 0.0, 0.0]}     # rad/s
  trim: {to: [trim_split.u], value: [2.10526, 2.10526, 2.10526]}   # V
outports:
  command: command.y   # [roll, pitch, yaw] command voltages, V
blocks:
  error_split: {type: Demux}
  rate_split:  {type: Demux}
  trim_split:  {type: Demux}
  pid_roll:    {type: PID, params: {kd: $roll_kd, z1: $roll_z1, z2: $roll_z2, u_limit: $roll_u_limit}}
  pid_pitch:   {type: PID, params: {kd: $pitch_kd, z1: $pitch_z1, z2: $pitch_z2,
                u_limit: $pitch_u_limit}}
  pid_yaw:     {type: PID, params: {kd: $yaw_kd, z1: $yaw_z1, z2: $yaw_z2, u_limit: $yaw_u_limit}}
  command:     {type: Mux}
connections:
  - error_split.x -> pid_roll.error
  - rate_split.x -> pid_roll.rate
  - trim_split.x -> pid_roll.trim
  - error_split.y -> pid_pitch.error
  - rate_split.y -> pid_pitch.rate
  - trim_split.y -> pid_pitch.trim
  - error_split.z -> pid_yaw.error
  - rate_split.z -> pid_yaw.rate
  - trim_split.z -> pid_yaw.trim
  - pid_roll.command -> command.a
  - pid_pitch.command -> command.b
  - pid_yaw.command -> command.c
simulation: {dt: 0.01, duration: 10.0, integrator: rk4, seed: 1}
log: {every: 1.0, signals: [command.y]}
