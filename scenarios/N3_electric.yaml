# N3_cylinder's three-stage lift driven by an electric ball-screw
# actuator in place of its cylinders: a 5 kW servo motor (1.5 N m/A,
# 40 A, 560 V), a 1:20 gearbox and a 20 mm lead screw (90 % forward, 80 %
# back-driving), whose stall force of 3.39e5 N holds the 2.62e5 N at h_0
# with 29 % to spare; its top speed, 0.059 m/s at the screw, raises the
# platform at 0.199 m/s at the top, where the lever is longest (the
# screw's 0.40 m stroke lifts it
# 2.1 m), so the plan asks for 0.18 m/s. The speed controller commands
# the motor's speed loop; the holding brake engages while the command is
# zero. Its position gain is a quarter of the default (a tenth of the
# speed loop's bandwidth at h_e, 27.7 1/s), with which the lift rang at
# 8 Hz from t = 0.5 s, peaks of 8.6 m/s^2 on the minimal model:
# `lift-drake analyze N3_electric --model minimal` finds the 7.9 Hz mode
# growing there (docs/guide/analyze.md); at 6.9 1/s it does not, and the
# run peaks at 0.24 m/s^2.
name: N3_electric
description: "Three stages, electric ball screw, 3D plant"
model: plant
controller: speed_tracking
speed_tracking: {position_gain: 6.9}
duration: 14.0
simulator: {integration_scheme: runge_kutta5, accuracy: 1.0e-6,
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
  limits: {max_speed: 0.18, max_acceleration: 0.2, max_jerk: 1.0}
drive:
  type: electric
