# Table 10, case B3 (refined): k_c three times, sigma_c four times the
# designed values, as printed.
name: B3
description: "Case B3 (refined): k_c = 3.924e6 N/m, sigma_c = 6.439e5 N s/m, 3D plant"
model: plant
lift:
  control: {actuation_time: 2.5, proportional_gain: 3.924e6, derivative_gain: 6.439e5}
