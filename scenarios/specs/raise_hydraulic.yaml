# lift-drake tune: raise B1_hydraulic's lift 0.3 -> 1.0 m within 8 s with
# any payload from 0 to 2000 kg, |h''| <= 0.6 m/s^2, overshoot <= 0.5 %,
# settled within 1 % of h_e at most 1 s after the motion; the chamber's
# pressure within the relief's cracking pressure and the commanded flow
# within the pump's (their defaults: max_pressure, max_flow).
# The base's own valve controller (pressure feedback for zeta_h = 0.5)
# rings against the 35 Hz spool at 0 kg: the tuner has work to do.
name: raise_hydraulic
base: B1_hydraulic
motion_time: 8.0
max_overshoot: 0.5
max_settling_time: 1.0
settling_band: 0.01
max_acceleration: 0.6
payload_range: [0.0, 2000.0]
max_evaluations: 30
