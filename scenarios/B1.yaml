# Table 10, case B1 (reference): T_a = 2.5 s, gains designed for
# f_n = 5 Hz, xi = 2 (Table 3: k_c = 1.308e6 N/m, sigma_c = 1.610e5 N s/m).
name: B1
description: "Case B1 (reference): designed gains, 3D plant"
model: plant
lift:
  control: {actuation_time: 2.5}
