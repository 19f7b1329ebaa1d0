# The ITHACO Type A reaction wheel (thesis Figure 2.4, Bialke 1998) as a subsystem.
# Wiring reconstructed in shared/reference/reaction_wheel.md section 1.2 ([R] choices are
# flagged in each block's docstring). Inputs: torque command voltage, bus voltage, current
# limit. Outputs: reaction torque on the body, wheel speed, momentum, motor current, bus current,
# and the friction trim: the command that holds this wheel at its initial speed omega0 and
# temperature (FrictionTrim, eq 2.21 through blocks.wheel.friction_torque), for the PID.
schema: 1
diagram: wheel
description: reaction wheel, five sub-blocks and the rotor
parameters:
  omega0: 25.0          # initial wheel speed, rad/s (Table 2.3: 20-30; any sign)
  temperature_c: 23.0   # bearing temperature, degC (Table 2.3)
  period_s: 0.01        # sample period of the driver and ripple blocks = base step, s
  ripple_scale: 1.0     # multiplier on the torque ripple (noise robustness study)
inports:                # values: what drives them when this file runs on its own
  command: {to: [motor.command], value: 2.0}   # torque command voltage, V
  v_bus: {to: [emf.v_bus], value: 8.0}         # bus voltage, V
  i_max: {to: [motor.i_max], value: 1.0}       # motor current limit, A
outports:
  torque: rotor.reaction_torque
  speed: rotor.speed
  momentum: rotor.momentum
  current: motor.current
  bus_current: emf.bus_current
  valid: emf.valid
  trim: trim.trim       # friction trim at omega0 and temperature_c, V
blocks:
  motor:   {type: MotorTorqueControl, params: {period_s: $period_s}}
  limiter: {type: SpeedLimiter}
  emf:     {type: EMFTorqueLimiting}
  ripple:  {type: MotorDisturbances, params: {period_s: $period_s, ripple_scale: $ripple_scale}}
  bearing: {type: BearingFriction, params: {temperature_c: $temperature_c}}
  rotor:   {type: Rotor, params: {omega0: $omega0}}
  trim:    {type: FrictionTrim, params: {omega0: $omega0, temperature_c: $temperature_c}}
connections:
  - rotor.speed -> limiter.speed
  - limiter.v_speed -> motor.v_speed
  - rotor.speed -> emf.speed
  - motor.current -> emf.current
  - emf.v_emf -> motor.v_emf
  - motor.torque -> ripple.tau_m
  - rotor.angle -> ripple.theta
  - rotor.speed -> ripple.omega
  - rotor.speed -> bearing.speed
  - motor.torque -> rotor.motor_torque
  - ripple.ripple -> rotor.ripple
  - bearing.friction -> rotor.friction
  - bearing.noise -> rotor.noise
simulation: {dt: 0.01, duration: 60.0, integrator: rk4, seed: 1}
log: {every: 0.1, signals: [rotor.speed, rotor.reaction_torque, motor.current, emf.bus_current]}
