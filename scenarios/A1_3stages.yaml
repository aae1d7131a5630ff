# Case A1's lift with three scissor stages (geometry.stages: 3): the same
# bars, rollers and bar angles (14.5 to 56.4 deg), so h_0 = 3 x 0.3 m and
# h_e = 3 x 1.0 m; T_a = 2.5 s, gains designed for f_n = 5 Hz, xi = 2
# (eqs. 72-75 for N stages). The minimal model takes any N; the 3D models
# build one stage.
name: A1_3stages
description: "Case A1 with 3 stages: 0.9 -> 3.0 m, minimal model"
model: minimal
lift:
  geometry: {stages: 3}
  physical: {initial_height: 0.9, final_height: 3.0}
  control: {actuation_time: 2.5}
