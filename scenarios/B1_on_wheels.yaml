# Case B1's lift (0.3 -> 1.0 m, 2000 kg) on its chassis: the SAP plant
# with the base free on four compliant wheels (lift_drake.chassis), raised
# by the tracking controller's S-curve (0.5 m/s) across ground sloping
# 5 deg down toward -y, in the design wind of 12.5 m/s and a 400 N manual
# force, both toward -y (downhill). The chassis, tyre, wind and force
# values are the illustrative defaults of lift_drake.stability: a
# certification takes them from the standard. The static limit of this
# machine at the top is a 27.4 deg lateral slope with no wind.
name: B1_on_wheels
description: "B1's lift on the chassis: 5 deg slope, wind, manual force"
model: plant
controller: tracking
duration: 3.0
stability:
  on_wheels: true
  slope_lateral: 5.0
  wind_direction: 270.0
