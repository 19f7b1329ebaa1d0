# Fault isolation study of the thesis, section 4.1.3 (Figures 4.10-4.12): the three-axis
# ACS (acs.yaml, coupled body dynamics) with a bus-voltage fault on the roll wheel from
# t = 80 min and a current fault on the pitch wheel from t = 120 min, overlapping; the yaw
# wheel stays healthy and its observer must raise no flag. All axes step to setpoint_deg
# at t = 0 (run several at once with --batch setpoint_deg=3,5,7).
#   acsflow fdi isolation                 # runs this diagram with the three observers
schema: 1
diagram: isolation
description: faults on roll (V_bus, 80 min) and pitch (current, 120 min), yaw healthy
parameters:
  setpoint_deg: 5.0                      # all three axes, deg
  roll_vbus_faults: [[80, 241, 3.0]]     # 8 -> 3 V from t = 80 min (removal after the run)
  pitch_current_faults: [[120, 241, 0.3]]  # 1 -> 0.3 A from t = 120 min (ditto)
  roll_omega0: 25.0                      # initial wheel speeds, rad/s (any sign); the PIDs'
  pitch_omega0: 25.0                     #   friction trims follow (acs.yaml)
  yaw_omega0: 25.0
  roll_temperature_c: 23.0               # bearing temperatures, degC
  pitch_temperature_c: 23.0
  yaw_temperature_c: 23.0
  gyrostat: true                         # false: the thesis's eq 2.27 body
  momentum_dump: true                    # momentum dumping (acs.yaml MomentumDump)
  dt: 0.01                               # base step, s
blocks:
  acs:
    type: acs.yaml
    params:
      roll_omega0: $roll_omega0
      pitch_omega0: $pitch_omega0
      yaw_omega0: $yaw_omega0
      roll_temperature_c: $roll_temperature_c
      pitch_temperature_c: $pitch_temperature_c
      yaw_temperature_c: $yaw_temperature_c
      gyrostat: $gyrostat
      momentum_dump: $momentum_dump
      dt: $dt
      roll_setpoint_deg: $setpoint_deg
      pitch_setpoint_deg: $setpoint_deg
      yaw_setpoint_deg: $setpoint_deg
      roll_vbus_faults: $roll_vbus_faults
      pitch_current_faults: $pitch_current_faults
  # the FDI scheme (Figure 3.8) on every wheel: fdi/acs.yaml, one detector per axis
  fdi:
    type: fdi/acs.yaml
    params: {roll_temperature_c: $roll_temperature_c, pitch_temperature_c: $pitch_temperature_c,
             yaw_temperature_c: $yaw_temperature_c}
connections:
  - acs.command_avg -> fdi.command
  - acs.clipped_avg -> fdi.clipped
  - acs.torque_avg -> fdi.torque
  - acs.wheel_speed -> fdi.speed
  - acs.speed_avg -> fdi.mean_speed
  - acs.setpoint -> fdi.setpoint
simulation: {dt: $dt, duration: 14400.0, integrator: rk4, seed: 1}   # 240 min
log:
  every: 6.0              # 0.1 min
  signals: [acs.angle, acs.setpoint, acs.command_avg, acs.clipped_avg, acs.torque_avg, acs.wheel_speed,
            acs.wheel_current, acs.v_bus, acs.i_max, fdi.residual, fdi.filtered, fdi.upper,
            fdi.lower, fdi.outside, fdi.flag, fdi.onset_min, fdi.severity]
