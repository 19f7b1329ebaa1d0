# Isolation logic across the wheels (blocks/isolation.py IsolationMask, fault-propagation
# masking): a wheel's declaration is held while another wheel's declaration of a higher
# class (severity) stands or stood within release_min, raised once it persists past the
# mask. Inports and outports are the wheels' vectors [roll, pitch, yaw] (maskable's length):
# the flags and severities of the per-wheel detectors (fdi/acs.yaml's Mux'd outputs, or a
# campaign chain's replayed ones, fdi/studies/replays.py isolation).
schema: 1
diagram: isolation_mask
description: fault-propagation masking of the wheels' declarations
parameters:
  release_min: 30.0            # the mask stands this long after the masking flag fell, min [R]
  maskable: [1.0, 1.0, 1.0]    # per wheel: 1 its declarations may be held, 0 never
  sample_s: 6.0                # FDI sample period, s
inports:
  flag: {to: [mask.flag], value: [0.0, 0.0, 0.0]}           # raw declarations per wheel
  severity: {to: [mask.severity], value: [0.0, 0.0, 0.0]}   # 0 none, 1 small, 2 medium, 3 large
outports:
  flag: mask.flag   # raised declarations
  held: mask.held   # 1 while a wheel's declaration is held
blocks:
  mask: {type: IsolationMask, params: {release_min: $release_min, maskable: $maskable,
         period_s: $sample_s}}
simulation: {dt: 6.0, duration: 600.0, integrator: euler, seed: 0}
log: {every: 6.0, signals: [mask.flag, mask.held]}
