# lift-drake sweep: case A1's lift from an empty platform to 1.5 x the
# rated 2000 kg, under five designed closed-loop frequencies (eqs. 72-75):
# 7 x 5 = 35 cases of 10 s on the minimal model.
name: payload_gain
base: A1
fields:
  - path: lift.inertia.load_mass
    range: {start: 0.0, stop: 3000.0, num: 7}
  - path: lift.control.natural_frequency
    values: [2.0, 3.0, 5.0, 8.0, 12.0]
