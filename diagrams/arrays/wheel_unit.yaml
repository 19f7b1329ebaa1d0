# One wheel of an array: the high-fidelity reaction wheel (../wheel.yaml, thesis Figure 2.4)
# with its own bus-voltage / current-limit fault schedule (section 4). Its outports are what
# the array diagrams route per wheel: reaction torque about its spin axis, speed, momentum
# J*Omega, motor current, friction trim at omega0, and the fault schedule's V_bus and i_max.
schema: 1
diagram: wheel_unit
description: one wheel of an array with its fault schedule
parameters:
  omega0: 25.0          # initial wheel speed, rad/s (any sign)
  temperature_c: 23.0   # bearing temperature, degC
  period_s: 0.01        # the wheel's driver/ripple sample period = the base step, s
  # fault rows [onset_min, removal_min, value]: V_bus nominal 8 V (0 = total loss),
  # current limit nominal 1 A; [] = healthy
  vbus_faults: []
  current_faults: []
inports:
  command: {to: [wheel.command], value: 2.10526}   # command voltage, V
outports:
  torque: wheel.torque
  speed: wheel.speed
  momentum: wheel.momentum
  current: wheel.current
  trim: wheel.trim
  v_bus: faults.v_bus
  i_max: faults.i_max
blocks:
  faults: {type: FaultSchedule, params: {vbus_faults: $vbus_faults, current_faults: $current_faults}}
  wheel:  {type: ../wheel.yaml, params: {omega0: $omega0, temperature_c: $temperature_c,
           period_s: $period_s}}
connections:
  - faults.v_bus -> wheel.v_bus
  - faults.i_max -> wheel.i_max
simulation: {dt: 0.01, duration: 60.0, integrator: rk4, seed: 1}
log: {every: 1.0, signals: [wheel.speed, wheel.torque]}
