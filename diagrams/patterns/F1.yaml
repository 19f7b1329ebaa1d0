# Fault pattern F1 of the thesis, section 4.2 (Figures 4.13-4.15; the rows below are
# shared/reference/thesis_tables/patterns.yaml, F1): five setpoints held 600 min each
# (0 -> 3 -> 7 -> 5 -> 4 -> 6 deg at t = 0, 600, 1200, 1800, 2400 min) on all three axes,
# 3000 min in all, with bus-voltage and current faults on one wheel.
# The three-axis ACS is diagrams/acs.yaml, used as a subsystem; every schedule is a parameter.
# Case 1 (4.2.1): faults on the yaw wheel only (the default). Cases 2 and 3 (4.2.2, 4.2.3):
# give the same rows to roll_*/pitch_* as well, e.g.
#   acsflow run diagrams/patterns/F1.yaml --set 'pitch_vbus_faults=[[100,200,4],...]' ...
# (the loader has no parameter-to-parameter references, so the rows are written per axis).
# 18M base steps at dt = 0.01 s: run it with the compiled backend.
schema: 1
diagram: F1
description: thesis fault pattern F1 (section 4.2), three axes, 3000 min
parameters:
  setpoint_deg: 3.0                      # segment 1, from t = 0 (from 0 deg)
  changes_min: [600, 1200, 1800, 2400]   # segments 2-5 start, min
  changes_deg: [7.0, 5.0, 4.0, 6.0]      # their setpoints, deg
  # [onset_min, removal_min, value]; nominal V_bus 8 V, current limit 1 A
  yaw_vbus_faults:
    - [100, 200, 4.0]     # F1-1  8 -> 4 V
    - [300, 400, 5.0]     # F1-2  8 -> 5 V
    - [700, 800, 4.0]     # F1-3  8 -> 4 V
    - [1750, 1900, 4.0]   # F1-6  8 -> 4 V (carried over into segment 4)
    - [2500, 2550, 3.0]   # F1-8  8 -> 3 V
  yaw_current_faults:
    - [750, 950, 0.4]     # F1-4  1 -> 0.4 A
    - [1300, 1400, 0.3]   # F1-5  1 -> 0.3 A
    - [2100, 2250, 0.5]   # F1-7  1 -> 0.5 A
    - [2650, 2800, 0.6]   # F1-9  1 -> 0.6 A
  roll_vbus_faults: []
  roll_current_faults: []
  pitch_vbus_faults: []
  pitch_current_faults: []
  roll_omega0: 25.0       # initial wheel speeds, rad/s (Table 2.3: 20-30; any sign); the
  pitch_omega0: 25.0      #   PIDs' friction trims follow (acs.yaml)
  yaw_omega0: 25.0
  roll_temperature_c: 23.0   # bearing temperatures, degC
  pitch_temperature_c: 23.0
  yaw_temperature_c: 23.0
  gyrostat: true          # false: the thesis's eq 2.27 body (side-by-side runs)
  momentum_dump: true     # momentum dumping (acs.yaml MomentumDump)
  disturbance_bias: [0.0, 0.0, 0.0]   # constant external torque, N*m per axis
  dt: 0.01                # base step, s
outports:                 # when used as a subsystem (diagrams/fdi/demo.yaml): the telemetry
  command_avg: acs.command_avg
  clipped_avg: acs.clipped_avg
  torque_avg: acs.torque_avg
  wheel_speed: acs.wheel_speed
  speed_avg: acs.speed_avg
  setpoint: acs.setpoint
blocks:
  acs:
    type: ../acs.yaml
    params:
      roll_omega0: $roll_omega0
      pitch_omega0: $pitch_omega0
      yaw_omega0: $yaw_omega0
      roll_temperature_c: $roll_temperature_c
      pitch_temperature_c: $pitch_temperature_c
      yaw_temperature_c: $yaw_temperature_c
      gyrostat: $gyrostat
      momentum_dump: $momentum_dump
      disturbance_bias: $disturbance_bias
      dt: $dt
      roll_setpoint_deg: $setpoint_deg
      roll_changes_min: $changes_min
      roll_changes_deg: $changes_deg
      pitch_setpoint_deg: $setpoint_deg
      pitch_changes_min: $changes_min
      pitch_changes_deg: $changes_deg
      yaw_setpoint_deg: $setpoint_deg
      yaw_changes_min: $changes_min
      yaw_changes_deg: $changes_deg
      roll_vbus_faults: $roll_vbus_faults
      roll_current_faults: $roll_current_faults
      pitch_vbus_faults: $pitch_vbus_faults
      pitch_current_faults: $pitch_current_faults
      yaw_vbus_faults: $yaw_vbus_faults
      yaw_current_faults: $yaw_current_faults
  # the FDI scheme (Figure 3.8) on every wheel: ../fdi/acs.yaml, one detector per axis
  fdi:
    type: ../fdi/acs.yaml
    params: {roll_temperature_c: $roll_temperature_c, pitch_temperature_c: $pitch_temperature_c,
             yaw_temperature_c: $yaw_temperature_c}
connections:
  - acs.command_avg -> fdi.command
  - acs.clipped_avg -> fdi.clipped
  - acs.torque_avg -> fdi.torque
  - acs.wheel_speed -> fdi.speed
  - acs.speed_avg -> fdi.mean_speed
  - acs.setpoint -> fdi.setpoint
simulation: {dt: $dt, duration: 180000.0, integrator: rk4, seed: 1}   # 3000 min
log:
  every: 6.0              # 0.1 min, the thesis's sampling period
  signals: [acs.angle, acs.setpoint, acs.command_avg, acs.clipped_avg, acs.torque_avg, acs.wheel_speed,
            acs.wheel_current, acs.v_bus, acs.i_max, fdi.residual, fdi.filtered, fdi.upper,
            fdi.lower, fdi.outside, fdi.flag, fdi.onset_min, fdi.severity]
