# Three scissor stages driven by the paper's roller force: case B1's lift
# (Tables 1-3: the same bars, rollers, platform, 2000 kg load) stacked three
# high, so the bar angle runs 14.5 -> 56.4 deg as in B1 and the platform
# rises 0.9 -> 3.0 m (h = 3 L sin(theta)). T_a = 2.5 s; the PD gains are
# designed for f_n = 5 Hz, xi = 2 (eqs. 72-75 for N stages). Every model
# runs it: the 3D models build the 12 bars and their 26 joints.
name: N3_roller
description: "Three stages, roller force: 0.9 -> 3.0 m, 3D plant"
model: plant
lift:
  geometry: {stages: 3}
  physical: {initial_height: 0.9, final_height: 3.0}
  control: {actuation_time: 2.5}
