# Three scissor stages driven by a hydraulic cylinder: the lift of
# N3_roller with the paper's roller force replaced by a cylinder on each
# pantograph, pinned to the ground at G = (0.9, 0) m and to the first
# stage's bar OB at d = 0.6 m from O (its middle), half the force on each.
# Its length runs from 0.353 m at h_0 = 0.9 m to 0.757 m at h_e = 3.0 m,
# within a 0.30-0.80 m cylinder (closed/open pin-to-pin lengths); it
# lengthens monotonically over the stroke (dl/dtheta > 0). The holding
# force is largest at the bottom of the stroke: 2.62e5 N at h_0 against
# 0.96e5 N at h_e (eq. 39 through the cylinder's lever, see
# `lift-drake statics`). The PD acts on the cylinder's length, its gains
# designed for f_n = 5 Hz, xi = 2 (eqs. 72-75 in that coordinate).
name: N3_cylinder
description: "Three stages, cylinder: 0.9 -> 3.0 m, 3D plant"
model: plant
lift:
  geometry: {stages: 3}
  physical: {initial_height: 0.9, final_height: 3.0}
  actuator:
    type: cylinder
    base_pin: [0.9, 0.0]
    bar_pin_distance: 0.6
    closed_length: 0.30
    open_length: 0.80
  control: {actuation_time: 2.5}
