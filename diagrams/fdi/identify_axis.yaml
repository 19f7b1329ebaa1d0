# Fault identification on one envelope axis: envelope_axis.yaml's plant (any setpoint
# schedule, speed, temperature, sustained torque, fault rows: axis.* parameters) feeding
# one wheel slot with identification (wheel_fdi.yaml: the physics CUSUM detector and
# FaultIdentifier). fdi/studies/recovery_identification.py runs the thesis-condition and
# envelope fault runs through it, e.g.
#   acsflow run diagrams/fdi/identify_axis.yaml --set current_faults='[[30,61,0.2]]' --set vbus_faults=[]
schema: 1
diagram: identify_axis
description: one envelope axis, its detector and the fault identification
parameters:
  temperature_c: 23.0           # bearing temperature, degC (wheel and detector)
  vbus_faults: [[20, 61, 3.0]]  # fault rows [onset_min, removal_min (after the run), V]
  current_faults: []            # fault rows [onset_min, removal_min, A]
blocks:
  axis: {type: envelope_axis.yaml, params: {temperature_c: $temperature_c,
         vbus_faults: $vbus_faults, current_faults: $current_faults}}
  fdi: {type: wheel_fdi.yaml, params: {temperature_c: $temperature_c}}
connections:
  - axis.command_avg -> fdi.command
  - axis.clipped_avg -> fdi.clipped
  - axis.torque_avg -> fdi.torque
  - axis.wheel_speed -> fdi.speed
  - axis.speed_avg -> fdi.mean_speed
  - axis.setpoint -> fdi.setpoint
simulation: {dt: 0.01, duration: 3600.0, integrator: rk4, seed: 1}   # 60 min
log:
  every: 6.0
  signals: [axis.setpoint, axis.wheel_speed, fdi.flag, fdi.onset_min, fdi.v_bus,
            fdi.v_bus_sigma, fdi.i_max, fdi.i_max_sigma, fdi.identifiable, fdi.kind]
