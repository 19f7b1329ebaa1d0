# The satellite's operating envelope (issue #15): the ranges every FDI study draws its
# fault-free and faulty scenarios from (fdi/scenarios/envelope.py: load, check, sample). Ranges are
# [low, high], inclusive. Read by fdi/studies/envelope_runs.py (one-axis runs of
# diagrams/fdi/envelope_axis.yaml) and, for the three-axis campaign, by
# fdi/scenarios/envelope_campaign.py (diagrams/acs.yaml parameters: fdi/scenarios/parameters.py).
schema: 1
envelope: satellite
description: setpoints, slews, wheel speeds, sustained torques, temperatures, noise
duration_min: 3000.0            # one scenario, min (50 axis-hours on one axis)
axes: [roll, pitch, yaw]        # which wheel a one-axis scenario is (inertia and PID gains)
setpoint_deg: [-10.0, 10.0]     # every held setpoint, deg (slews go both ways)
min_slew_deg: 0.5               # consecutive setpoints differ by at least this, deg
dwell_min: [40.0, 400.0]        # time between setpoint changes, min
wheel_speed: [5.0, 60.0]        # |initial wheel speed|, rad/s; sign drawn with probability 1/2
temperature_c: [0.0, 40.0]      # bearing temperature, degC (telemetered: the detector reads it)
torque_bias: [-1.0e-4, 1.0e-4]  # sustained external torque per axis, N*m (dumping on)
torque_orbital: [0.0, 3.0e-5]   # orbital-period (95 min) amplitude, N*m; |bias| + amplitude <= max |bias|
sigma_factor: [0.0, 2.0]        # disturbance sigma over the nominal 5.68e-5 N*m
momentum_dump: true             # required for sustained torques
