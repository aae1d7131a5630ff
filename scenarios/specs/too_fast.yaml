# lift-drake tune: an infeasible specification. 0.7 m in 1 s needs at least
# 2 sqrt(0.7 / 0.6) = 2.2 s at 0.6 m/s^2: the tuner reports the best
# compromise and the limit that binds (the motion time).
name: too_fast
base: A1
motion_time: 1.0
max_acceleration: 0.6
payload_range: [0.0, 2000.0]
max_evaluations: 30
