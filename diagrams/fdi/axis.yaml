# The thesis's FDI scheme for one axis (Figure 3.8): the closed attitude loop (../axis.yaml:
# setpoint, PID, wheel, body; its 6-s averaged command and torque), then the detector of
# its wheel: trim reference, residual generator (the ATDNN observer by default, chosen by
# the `detector` parameter, the type of `detect`: detectors/atdnn.yaml, linear.yaml, ...), the
# 25-min moving average, the threshold comparator with the threshold curves and the 20-min
# decision. One setpoint change at t = 0 and a fault at t = 100 min (section 4.1), e.g.
#   acsflow run diagrams/fdi/axis.yaml --set "vbus_faults=[[100, 201, 3.0]]"  (removal after
#   the 200-min run: never removed)
schema: 1
diagram: fdi_axis
description: "Figure 3.8, one axis: plant loop, trim reference, observer, decision"
parameters:
  setpoint_deg: 5.0               # deg
  vbus_faults: [[100, 201, 4.0]]  # V_bus fault rows [onset_min, removal_min, V]
  current_faults: []              # current-limit fault rows
  inertia: 22.0                   # kg*m^2 (yaw)
  kd: -1320.0                     # V*s/rad (-60*I)
  omega0: 25.0                    # rad/s
  temperature_c: 23.0             # bearing temperature, degC (wheel and trim reference)
  detector: detectors/atdnn.yaml  # the residual generator slot: atdnn, linear, baseline, gru,
                                  #   confirmed (A confirmed by B) .yaml in detectors/
  model: ../../models/yaw.npz     # its trained file (not read by linear, baseline)
  curves: ../../models/yaw_thresholds.npz   # its threshold curves (fdi/decision/thresholds.py)
  dt: 0.01                        # base step, s
blocks:
  axis:
    type: ../axis.yaml
    params: {setpoint_deg: $setpoint_deg, vbus_faults: $vbus_faults,
             current_faults: $current_faults, inertia: $inertia, kd: $kd, omega0: $omega0,
             temperature_c: $temperature_c, dt: $dt}
  detect: {type: $detector, params: {model: $model, curves: $curves, temperature_c: $temperature_c}}
connections:
  - axis.command_avg -> detect.command
  - axis.clipped_avg -> detect.clipped
  - axis.torque_avg -> detect.torque
  - axis.wheel_speed -> detect.speed
  - axis.speed_avg -> detect.mean_speed
  - axis.setpoint -> detect.setpoint
simulation: {dt: $dt, duration: 12000.0, integrator: rk4, seed: 1}   # 200 min
log:
  every: 6.0
  signals: [axis.angle, axis.setpoint, axis.command_avg, axis.torque_avg, axis.wheel_speed,
            axis/wheel.current, axis/faults.v_bus, axis/faults.i_max,
            detect.residual, detect.filtered, detect.upper, detect.lower, detect.outside,
            detect.since_min, detect.flag, detect.onset_min, detect.severity]
