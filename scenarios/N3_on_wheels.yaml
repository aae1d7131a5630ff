# N3_roller's three-stage lift (0.9 -> 3.0 m, 2000 kg) on its chassis:
# the SAP plant with the base free on four compliant wheels
# (lift_drake.chassis), raised by the tracking controller's S-curve on
# ground sloping 3 deg down toward -y, in the design wind of 12.5 m/s and
# a 400 N manual force, both toward -y (downhill, the worst direction).
# The chassis, tyre, wind and force values are the illustrative defaults
# of lift_drake.stability: a certification takes them from the standard
# (EN 280-1 / ISO 16368, ANSI A92.20, CSA B354.6). The static limit of
# this machine at the top is a 13.3 deg lateral slope with no wind; the
# run records the wheel reactions, the chassis tilt and the tip margin,
# and stops as "tipped" should the centre of gravity pass a tipping line.
name: N3_on_wheels
description: "Three stages on the chassis: 3 deg slope, wind, manual force"
model: plant
controller: tracking
duration: 8.0
lift:
  geometry: {stages: 3}
  physical: {initial_height: 0.9, final_height: 3.0}
  control: {actuation_time: 2.5}
stability:
  on_wheels: true
  slope_lateral: 3.0
  wind_direction: 270.0
