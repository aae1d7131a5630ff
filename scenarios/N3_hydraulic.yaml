# N3_cylinder's three-stage lift raised by its two cylinders as one
# single-acting hydraulic cylinder of their combined area (a 150 mm bore:
# two of 106 mm), holding 2.62e5 N at h_0 with 14.8 MPa; a pump of
# 120 L/min, a relief at 20-22 MPa and a pilot-operated check valve at the
# cylinders' ports (a counterbalance valve needs a double-acting cylinder,
# whose rod side pilots it: cylinder.acting: double, load_holding.type:
# counterbalance). The valve controller follows a 0.2 m/s plan.
name: N3_hydraulic
description: "Three stages, single-acting hydraulic cylinders, 3D plant"
model: plant
controller: valve_tracking
duration: 14.0
# The oil volumes' relaxation through the open check valve (up to 4.4e3
# 1/s at the chamber's smallest) is stiff: on the continuous models the
# implicit Radau 3 at 1e-5 follows the height as closely as Runge-Kutta 5
# at 1e-6 in a third of the time (docs/drives.md, Numerics).
simulator: {integration_scheme: radau3, accuracy: 1.0e-5,
            max_step_size: 0.05}
lift:
  geometry: {stages: 3}
  physical: {initial_height: 0.9, final_height: 3.0}
  actuator:
    type: cylinder
    base_pin: [0.9, 0.0]
    bar_pin_distance: 0.6
    closed_length: 0.30
    open_length: 0.80
tracking:
  plan: s_curve
  limits: {max_speed: 0.2, max_acceleration: 0.2, max_jerk: 1.0}
drive:
  type: hydraulic
  hydraulic:
    cylinder: {bore: 0.15, rod: 0.07}
    valve: {nominal_flow: 2.0e-3, laminar_pressure: 5.0e5}
    supply: {pump_flow: 2.0e-3}
    load_holding: {nominal_flow: 2.0e-3}
