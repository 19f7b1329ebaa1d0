# Faults on the 4-wheel pyramid (diagrams/arrays/pyramid4_fdi.yaml: a physics CUSUM detector
# and the fault identification on every wheel, recovery on): a total loss of w2 during a
# yaw slew, and w4's current limit at 0.15 A while the body holds its attitude.
#   acsflow fdi case diagrams/scenarios/pyramid.yaml
schema: 1
array: pyramid4
duration_min: 120
scenarios:
  - name: w2_lost_in_a_slew
    setpoints: {roll: [[0, 2.5]], yaw: [[0, 5.0], [40, -5.0]]}
    faults: {w2: [{kind: loss, onset_min: 30}]}
  - name: w4_current_limit
    setpoints: {pitch: [[0, -5.0]]}
    wheels: {w4: {omega0: 30.0, temperature_c: 35.0}}
    faults: {w4: [{kind: current, onset_min: 20, removal_min: 80, value: 0.15}]}
