# Table 10, case A3: T_a = 7.5 s.
name: A3
description: "Case A3: T_a = 7.5 s, minimal model"
model: minimal
lift:
  control: {actuation_time: 7.5}
