# The paper's lift (case B1, 3D plant) raised by a single-acting hydraulic
# cylinder pushing the front roller A, sized for it: a 110 mm bore holds
# the lift's 1.09e5 N at h_0 with 11.5 MPa, a relief at 20-22 MPa; a
# 96 L/min pump and a valve rated for it at 35 bar raise it along a
# 0.1 m/s plan (the rod's speed is |ds/dh| h' = tan(theta) h', 0.15 m/s at
# the top). The valve controller (valve_tracking) follows the plan with
# flow feedforward, position and pressure feedback designed from the
# drive and the lift linearized at h_e, for a damping ratio of 0.1 (0.5,
# the controller's default, rings against the 35 Hz spool with the lift
# empty: docs/drives.md); the pilot-operated check at the cylinder's port
# holds the load with the valve centred.
name: B1_hydraulic
description: "Case B1's lift on a hydraulic cylinder, valve controller"
model: plant
controller: valve_tracking
duration: 10.0
# The oil volumes' relaxation through the open check valve (up to 4.4e3
# 1/s at the chamber's smallest) is stiff: on the continuous models the
# implicit Radau 3 at 1e-5 follows the height as closely as Runge-Kutta 5
# at 1e-6 in a third of the time (docs/drives.md, Numerics).
simulator: {integration_scheme: radau3, accuracy: 1.0e-5,
            max_step_size: 0.05}
tracking:
  plan: s_curve
  limits: {max_speed: 0.1, max_acceleration: 0.2, max_jerk: 1.0}
valve_tracking: {damping_ratio: 0.1}
drive:
  type: hydraulic
  hydraulic:
    cylinder: {bore: 0.11, rod: 0.05}
    valve: {nominal_flow: 1.6e-3, laminar_pressure: 5.0e5}
    supply: {pump_flow: 1.6e-3}
    load_holding: {nominal_flow: 1.6e-3}
