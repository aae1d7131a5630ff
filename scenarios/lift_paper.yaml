# The paper's lift, Tables 1-3 (SI units). Load with
# lift_drake.parameters.load_lift_parameters; omitted fields keep these values.
geometry:
  bar_length: 1.2
  bar_thickness: 0.06
  bar_width: 0.025
  platform_length: 1.35
  platform_thickness: 0.08
  platform_width: 1.0
  roller_diameter: 0.04
  roller_width: 0.075
inertia:
  load_mass: 2000.0
  bar_mass: 14.148
  bar_moments: [0.004981, 1.698, 1.702]
  platform_mass: 848.88
  platform_moments: [71.193, 199.7, 129.4]
  roller_mass: 0.741
  roller_moments: [0.0001482, 0.0004213, 0.0004213]
physical:
  gravity: 9.807
  viscous_damping: 100.0
  initial_height: 0.3
  final_height: 1.0
control:
  actuation_time: 2.5
  natural_frequency: 5.0
  damping_ratio: 2.0
