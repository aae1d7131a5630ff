# Table 10, case A2: T_a = 5 s.
name: A2
description: "Case A2: T_a = 5 s, minimal model"
model: minimal
lift:
  control: {actuation_time: 5.0}
