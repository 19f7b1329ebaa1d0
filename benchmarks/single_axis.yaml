# The performance issue's single-axis benchmark loop (thesis Figure 2.2, simplified):
# setpoint step 0 -> 5 deg at t = 0, PID K_d (s + z1)(s + z2)/s with the derivative acting on
# the measured body rate, the linear reaction wheel of eq 2.13 built from generic blocks, the
# rigid body 1/(I s^2), the command clipped to +-5 V. benchmarks/peers.py runs the same loop
# in acsflow (compiled, interpreted), hand-written plain Python and numba, bdsim, PathSim and
# python-control, and compares trajectories.
#
# Wheel, eq 2.13 with Table 2.2 values:
#   F_w(s) = -G_d k_t J s / (J s + tau_v) = -G_d k_t s / (s + 1/tau_s),  tau_s = J / tau_v
#          = -G_d k_t (u - lag(u)),  lag = 1/(tau_s s + 1) (FirstOrderLag)
#   G_d = 0.19 A/V, k_t = 0.029 N*m/A, J = 0.0077 kg*m^2, tau_v = 3.84e-4 N*m*s
#   -> G_d k_t = 0.00551 N*m/V, tau_s = 0.0077 / 3.84e-4 = 20.0520833 s
# PID: |K_d| = 700 V*s/rad, z1 = 0.1 1/s, z2 = 0.01 1/s. acsflow's sign convention: F_w
# carries the minus sign (a positive command voltage spins the wheel up and pushes the body
# the other way), so the loop is stable with kd = -700 (PID.command = kd*((z1+z2)*e +
# z1*z2*int(e) - rate)). u_limit is set out of reach: the benchmark's controller is the plain
# linear C(s) (no conditional-integration anti-windup), as in the hand-written peers.
schema: 1
diagram: single_axis
description: performance benchmark, single-axis loop with the linear wheel (eq 2.13)
parameters:
  setpoint_rad: 0.0872664625997  # 5 deg (step 0 -> 5 deg at t = 0)
  kd: -700.0            # V*s/rad; |K_d| = 700, negative because F_w carries the minus sign
  z1: 0.1               # 1/s
  z2: 0.01              # 1/s
  wheel_gain: "-0.00551 N*m/V"  # -G_d*k_t = -0.19*0.029
  tau_s: 20.0520833333  # J/tau_v = 0.0077/3.84e-4, s
  inertia: 22.0         # kg*m^2 (Body1Axis)
  v_low: -5.0           # command clip, V
  v_high: 5.0
blocks:
  setpoint: {type: Step, params: {step_time_s: 0.0, initial: 0.0, final: $setpoint_rad}}
  pid:      {type: PID, params: {kd: $kd, z1: $z1, z2: $z2, u_limit: 1.0e12}}
  clip:     {type: Saturation, params: {lower: $v_low, upper: $v_high}}
  lag:      {type: FirstOrderLag, params: {tau_s: $tau_s}}
  hp:       {type: Sum, params: {sign_a: 1.0, sign_b: -1.0}}     # u - lag(u) = (tau_s s/(tau_s s + 1)) u
  wheel:    {type: Gain, params: {k: $wheel_gain}}                  # -G_d k_t
  nodist:   {type: Constant, params: {value: 0.0}}
  notrim:   {type: Constant, params: {value: 0.0}}                # the linear wheel needs no trim
  error:    {type: Sum, params: {sign_a: 1.0, sign_b: -1.0}}     # setpoint - angle
  body:     {type: Body1Axis, params: {inertia: $inertia}}
connections:
  - setpoint.y -> error.a
  - body.angle -> error.b
  - error.y -> pid.error
  - notrim.y -> pid.trim
  - body.rate -> pid.rate
  - pid.command -> clip.u
  - clip.y -> lag.u
  - clip.y -> hp.a
  - lag.y -> hp.b
  - hp.y -> wheel.u
  - wheel.y -> body.torque
  - nodist.y -> body.disturbance
simulation: {dt: 0.01, duration: 600.0, integrator: rk4, seed: 1}
log: {every: 0.01, signals: [body.angle, body.rate]}   # every base step, as the hand loops
