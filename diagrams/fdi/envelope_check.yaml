# The physics detector in the loop, both decisions side by side: one axis anywhere in the
# envelope (envelope_axis.yaml) feeding detectors/physics.yaml (20-min rule) and
# detectors/physics_cusum.yaml (CUSUM). The default is a large fault under a sustained
# external torque, e.g.
#   acsflow run diagrams/fdi/envelope_check.yaml --set disturbance_bias=-1e-4 --set omega0=-40
schema: 1
diagram: envelope_check
description: one envelope axis with the physics detector, 20-min rule and CUSUM
parameters:
  setpoint_deg: -7.5
  vbus_faults: [[60, 101, 3.0]]   # V_bus fault rows [onset_min, removal_min (after the run), V]
  current_faults: []
  inertia: 22.0
  kd: -1320.0
  omega0: 25.0
  temperature_c: 23.0
  disturbance_bias: 1.0e-4
  disturbance_sigma: 5.68e-5
  temperature_known: true
  dt: 0.01
blocks:
  axis:
    type: envelope_axis.yaml
    params: {setpoint_deg: $setpoint_deg, vbus_faults: $vbus_faults,
             current_faults: $current_faults, inertia: $inertia, kd: $kd, omega0: $omega0,
             temperature_c: $temperature_c, disturbance_bias: $disturbance_bias,
             disturbance_sigma: $disturbance_sigma, dt: $dt}
  rule:  {type: detectors/physics.yaml, params: {temperature_c: $temperature_c,
          temperature_known: $temperature_known}}
  cusum: {type: detectors/physics_cusum.yaml, params: {temperature_c: $temperature_c,
          temperature_known: $temperature_known}}
connections:
  - axis.command_avg -> rule.command
  - axis.clipped_avg -> rule.clipped
  - axis.torque_avg -> rule.torque
  - axis.wheel_speed -> rule.speed
  - axis.speed_avg -> rule.mean_speed
  - axis.setpoint -> rule.setpoint
  - axis.command_avg -> cusum.command
  - axis.clipped_avg -> cusum.clipped
  - axis.torque_avg -> cusum.torque
  - axis.wheel_speed -> cusum.speed
  - axis.speed_avg -> cusum.mean_speed
  - axis.setpoint -> cusum.setpoint
simulation: {dt: $dt, duration: 6000.0, integrator: rk4, seed: 1}   # 100 min
log:
  every: 6.0
  signals: [axis.setpoint, axis.command_avg, axis.clipped_avg, axis.torque_avg,
            axis.wheel_speed, rule.residual, rule.filtered, rule.flag, cusum.residual,
            cusum.filtered, cusum.upper, cusum.lower, cusum.flag, cusum.onset_min,
            cusum/decision/cusum.shift, cusum.severity]
