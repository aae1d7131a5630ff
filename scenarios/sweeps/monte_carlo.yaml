# lift-drake sweep: 200 random cases of case A1's lift: a payload uniform
# on 0-2500 kg, the designed gains detuned by a normal spread of the
# closed-loop frequency (5 Hz +- 0.5 Hz) and damping ratio (2 +- 0.2).
name: monte_carlo
base: A1
mode: random
samples: 200
seed: 1
fields:
  - path: lift.inertia.load_mass
    distribution: {kind: uniform, low: 0.0, high: 2500.0}
  - path: lift.control.natural_frequency
    distribution: {kind: normal, mean: 5.0, std: 0.5}
  - path: lift.control.damping_ratio
    distribution: {kind: normal, mean: 2.0, std: 0.2}
