# One setpoint change with one fault (thesis section 4.1, Tables 4.1-4.4): the axis steps
# from 0 to setpoint_deg at t = 0 and a bus-voltage or current fault hits its wheel at
# t = 100 min; 200 min in all (transient phase 100-120, intermediate 120-160, steady state
# > 160 min). The fault is given as rows [onset_min, removal_min, value] (a removal after
# the run's end: never removed); leave the other list empty, e.g.
#   acsflow run diagrams/setpoint.yaml --set setpoint_deg=4.5 --set 'vbus_faults=[[100, 201, 3.0]]'
#   acsflow run diagrams/setpoint.yaml --set 'vbus_faults=[]' --set 'current_faults=[[100, 201, 0.3]]'
# Section 4.1 faults: V_bus 8 -> 0, 0.5, 2, 3, 4, 5 V; current 1 -> 0.1, 0.3, 0.4, 0.5, 0.6 A.
# The thesis's other two axes stay healthy; the axes couple only through the gyroscopic
# terms of the revised eq 2.27 (~1e-8 N*m at these rates), so the faulty axis is simulated
# alone (axis.yaml; choose it with inertia and kd as in training.yaml).
schema: 1
diagram: setpoint
description: one setpoint change with a fault at t = 100 min (section 4.1), 200 min
parameters:
  setpoint_deg: 5.0               # the setpoint change, deg (Tables 4.1-4.4: 2.5-7.5)
  vbus_faults: [[100, 201, 4.0]]  # V_bus fault rows (default: 8 -> 4 V from t = 100 min)
  current_faults: []              # current-limit fault rows
  inertia: 22.0                   # kg*m^2 (yaw)
  kd: -1320.0                     # PID gain K_d for that axis, V*s/rad (-60*I)
  omega0: 25.0                    # initial wheel speed, rad/s
  temperature_c: 23.0     # bearing temperature, degC (the PID's trim follows, axis.yaml)
  dt: 0.01                        # base step, s
blocks:
  axis:
    type: axis.yaml
    params: {setpoint_deg: $setpoint_deg, vbus_faults: $vbus_faults,
             current_faults: $current_faults, inertia: $inertia, kd: $kd, omega0: $omega0,
             temperature_c: $temperature_c, dt: $dt}
simulation: {dt: $dt, duration: 12000.0, integrator: rk4, seed: 1}   # 200 min
log:
  every: 6.0              # 0.1 min
  signals: [axis/command_avg.y, axis/torque_avg.y, axis/body.angle, axis/setpoint.angle,
            axis/faults.v_bus, axis/faults.i_max, axis/pid.command, axis/wheel.speed,
            axis/wheel.current, axis/clipped_avg.y]
