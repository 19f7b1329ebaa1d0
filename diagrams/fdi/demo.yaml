# The main job (`make demo`, acsflow/demo.py): fault pattern F1 (../patterns/F1.yaml: the
# three-axis ACS through five setpoints and nine yaw-wheel faults over 3000 min, with the
# thesis's ATDNN on every wheel, f1/fdi) and, on the same telemetry in the same run, the
# recommended chain on every wheel (`best`: detectors/physics_cusum.yaml, the physics
# observer with the CUSUM decision and its committed curves, docs/envelope.md). Every F1
# parameter is f1.NAME (e.g. --set f1.yaw_omega0=20); another detector in `best`: --set
# detector=... and its *_model, *_curves. Vectors are [roll, pitch, yaw].
schema: 1
diagram: demo
description: F1 with the thesis ATDNN and the physics CUSUM side by side
parameters:
  detector: detectors/physics_cusum.yaml   # the recommended chain's slot (acs.yaml's)
  roll_model: ../../models/physics.npz
  roll_curves: ../../models/physics_cusum_thresholds.npz
  pitch_model: ../../models/physics.npz
  pitch_curves: ../../models/physics_cusum_thresholds.npz
  yaw_model: ../../models/physics.npz
  yaw_curves: ../../models/physics_cusum_thresholds.npz
  roll_temperature_c: 23.0    # bearing temperatures, degC (wheels and both detectors)
  pitch_temperature_c: 23.0
  yaw_temperature_c: 23.0
blocks:
  f1:
    type: ../patterns/F1.yaml
    params: {roll_temperature_c: $roll_temperature_c, pitch_temperature_c: $pitch_temperature_c,
             yaw_temperature_c: $yaw_temperature_c}
  best:
    type: acs.yaml
    params: {detector: $detector, roll_model: $roll_model, roll_curves: $roll_curves,
             pitch_model: $pitch_model, pitch_curves: $pitch_curves, yaw_model: $yaw_model,
             yaw_curves: $yaw_curves, roll_temperature_c: $roll_temperature_c,
             pitch_temperature_c: $pitch_temperature_c, yaw_temperature_c: $yaw_temperature_c}
connections:
  - f1.command_avg -> best.command
  - f1.clipped_avg -> best.clipped
  - f1.torque_avg -> best.torque
  - f1.wheel_speed -> best.speed
  - f1.speed_avg -> best.mean_speed
  - f1.setpoint -> best.setpoint
simulation: {dt: 0.01, duration: 180000.0, integrator: rk4, seed: 1}   # 3000 min
log:
  every: 6.0              # 0.1 min
  signals: [f1/acs.angle, f1/acs.setpoint, f1/acs.command_avg, f1/acs.clipped_avg,
            f1/acs.torque_avg, f1/acs.wheel_speed, f1/acs.wheel_current, f1/acs.v_bus,
            f1/acs.i_max, f1/fdi.residual, f1/fdi.filtered, f1/fdi.upper, f1/fdi.lower,
            f1/fdi.outside, f1/fdi.flag, f1/fdi.onset_min, f1/fdi.severity, best.residual,
            best.filtered, best.upper, best.lower, best.outside, best.flag, best.onset_min,
            best.severity]
