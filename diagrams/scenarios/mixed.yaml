# Three scenarios of the three-axis ACS with a detector on every wheel, one batch
# (`acsflow fdi case diagrams/scenarios/mixed.yaml`; format: fdi/scenarios/files.py). Fault lists
# of different lengths per wheel and per scenario; an axis not listed holds 0 deg at
# 25 rad/s, 23 degC, healthy.
schema: 1
description: per-axis setpoint schedules, wheel speeds and temperatures, several faults
duration_min: 600
scenarios:
  - name: roll_two_bus_drops
    setpoints:
      roll: [[0, 3.0], [300, 5.0]]
      pitch: [[0, 4.0]]
      yaw: [[0, 2.0], [200, 6.0]]
    wheels:
      roll: {omega0: 22.0, temperature_c: 30.0}
      yaw: {omega0: 20.0}
    faults:
      roll:
        - {kind: vbus, onset_min: 100, removal_min: 180, value: 3.0}
        - {kind: vbus, onset_min: 400, removal_min: 480, value: 2.0}
  - name: pitch_current_yaw_bus
    setpoints:
      roll: [[0, 2.5]]
      pitch: [[0, 5.0]]
      yaw: [[0, 4.0]]
    wheels:
      pitch: {omega0: 28.0, temperature_c: 15.0}
    faults:
      pitch: [{kind: current, onset_min: 150, removal_min: 260, value: 0.3}]
      yaw: [{kind: vbus, onset_min: 350, removal_min: 450, value: 3.0}]
    seed: 2
  - name: healthy
    setpoints:
      roll: [[0, 3.0]]
      pitch: [[0, 3.0]]
      yaw: [[0, 3.0], [300, 6.0]]
    seed: 3
