# The coupled three-axis ACS (../acs.yaml) with a detector on every wheel (acs.yaml here):
# the diagram scenario files run on (`acsflow fdi case FILE.yaml`, diagrams/scenarios/).
# Every schedule is acs.yaml's own parameter, set per scenario: acs.roll_setpoint_deg,
# acs.roll_changes_min / _deg, acs.roll_omega0, acs.roll_vbus_faults, ... The bearing
# temperatures are set here, for the wheels and their detectors' trim references alike.
schema: 1
diagram: three_axis
description: three-axis ACS with three detectors (Figure 3.8 per wheel)
parameters:
  roll_temperature_c: 23.0    # bearing temperatures, degC
  pitch_temperature_c: 23.0
  yaw_temperature_c: 23.0
blocks:
  acs:
    type: ../acs.yaml
    params: {roll_temperature_c: $roll_temperature_c, pitch_temperature_c: $pitch_temperature_c,
             yaw_temperature_c: $yaw_temperature_c}
  fdi:
    type: acs_old_tmp.yaml
    params: {roll_temperature_c: $roll_temperature_c, pitch_temperature_c: $pitch_temperature_c,
             yaw_temperature_c: $yaw_temperature_c}
connections:
  - acs.command_avg -> fdi.command
  - acs.clipped_avg -> fdi.clipped
  - acs.torque_avg -> fdi.torque
  - acs.wheel_speed -> fdi.speed
  - acs.speed_avg -> fdi.mean_speed
  - acs.setpoint -> fdi.setpoint
simulation: {dt: 0.01, duration: 36000.0, integrator: rk4, seed: 1}   # 600 min
log:
  every: 6.0
  signals: [acs.angle, acs.setpoint, acs.command_avg, acs.clipped_avg, acs.torque_avg,
            acs.wheel_speed, acs.wheel_current, acs.v_bus, acs.i_max, fdi.residual,
            fdi.filtered, fdi.upper, fdi.lower, fdi.outside, fdi.flag, fdi.onset_min, fdi.severity]
