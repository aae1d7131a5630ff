# lift-drake tune: raise the paper's lift 0.3 -> 1.0 m within 3 s, with any
# payload from 0 to 2000 kg, |F| <= 2.5e5 N, overshoot <= 0.5 %, settled
# within 1 % of h_e at most 1 s after the motion, |h''| <= 0.6 m/s^2.
# The paper's pole placement (5 Hz, xi = 2) with the plan at half the
# acceleration limit does not finish in time: the tuner has work to do.
name: raise_2000kg
base: A1
motion_time: 3.0
max_force: 2.5e+05
max_overshoot: 0.5
max_settling_time: 1.0
settling_band: 0.01
max_acceleration: 0.6
payload_range: [0.0, 2000.0]
