# Forced harmonic oscillator x'' = -x + t, x(0) = 1, x'(0) = 0: x = t + cos t - sin t,
# x' = 1 - sin t - cos t. The forcing reads the time at each stage of the integrator.
# Used by tests/runtime/test_integrators.py (order of accuracy, generated step).
schema: 1
diagram: forced_oscillator
description: two integrators, a gain and the clock
blocks:
  clock: {type: Clock}
  pos: {type: Integrator, params: {x0: 1.0}}
  vel: {type: Integrator, params: {x0: 0.0}}
  minus: {type: Gain, params: {k: -1.0}}
  force: {type: Sum}
connections:
  - pos.y -> minus.u
  - minus.y -> force.a
  - clock.y -> force.b
  - force.y -> vel.u
  - vel.y -> pos.u
simulation: {dt: 0.1, duration: 2.0, integrator: rk4, seed: 0}
log: {signals: [pos.y, vel.y]}
