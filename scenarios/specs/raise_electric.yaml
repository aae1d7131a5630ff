# lift-drake tune: raise N3_electric's three-stage lift 0.9 -> 3.0 m
# within 14 s with any payload from 0 to 2000 kg, |h''| <= 0.6 m/s^2,
# overshoot <= 0.5 %, settled within 1 % of h_e at most 1 s after the
# motion; the motor's current within the drive's 40 A and the commanded
# speed within its no-load speed (their defaults: max_current,
# max_motor_speed). The speed controller's default position gain (a tenth
# of the speed loop's bandwidth) rings at 8 Hz (the base ships a quarter
# of it): the tuner starts from the base's.
name: raise_electric
base: N3_electric
motion_time: 14.0
max_overshoot: 0.5
max_settling_time: 1.0
settling_band: 0.01
max_acceleration: 0.6
payload_range: [0.0, 2000.0]
max_evaluations: 30
