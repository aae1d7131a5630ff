# Table 10, case B2: the designed gains halved, as printed.
name: B2
description: "Case B2: k_c = 6.541e5 N/m, sigma_c = 8.049e4 N s/m, 3D plant"
model: plant
lift:
  control: {actuation_time: 2.5, proportional_gain: 6.541e5, derivative_gain: 8.049e4}
