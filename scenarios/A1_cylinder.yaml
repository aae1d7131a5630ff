# Case A1's lift driven by a hydraulic cylinder instead of the paper's
# roller force: pinned to the ground at G = (0.9, 0) m and to bar OB at
# 0.6 m from O (its middle); it lengthens from 0.353 m at h_0 to 0.757 m at
# h_e, within its 0.30-0.80 m stroke. The PD acts on its length; the gains
# are designed for f_n = 5 Hz, xi = 2 (eqs. 72-75 in the cylinder's
# coordinate). The minimal model takes a cylinder; the 3D models the roller.
name: A1_cylinder
description: "Case A1 with a cylinder actuator, minimal model"
model: minimal
lift:
  actuator:
    type: cylinder
    base_pin: [0.9, 0.0]
    bar_pin_distance: 0.6
    closed_length: 0.30
    open_length: 0.80
  control: {actuation_time: 2.5}
