# Harmonic oscillator x'' = -x, x(0) = 1, x'(0) = 0: x = cos t, x' = -sin t.
# Used by tests/runtime/test_scheduler.py (the velocity is -sin t).
schema: 1
diagram: oscillator
description: two integrators and a gain
blocks:
  pos: {type: Integrator, params: {x0: 1.0}}
  vel: {type: Integrator, params: {x0: 0.0}}
  minus: {type: Gain, params: {k: -1.0}}
connections:
  - pos.y -> minus.u
  - minus.y -> vel.u
  - vel.y -> pos.u
simulation: {dt: 0.1, duration: 2.0, integrator: rk4, seed: 0}
log: {signals: [pos.y, vel.y]}
