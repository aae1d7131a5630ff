# lift-drake sweep: the dynamic stability envelope of B1_on_wheels, the
# raise 0.3 -> 1.0 m on the chassis in the design wind, over the lateral
# slope and the payload: each case's smallest tip margin (m) is the
# heatmap; a case whose centre of gravity passes a tipping line stops as
# tipped (a failed row, its reason saying when).
name: tip_envelope
base: B1_on_wheels
fields:
  - path: stability.slope_lateral
    values: [0.0, 10.0, 20.0, 25.0, 30.0]
  - path: lift.inertia.load_mass
    values: [500.0, 1000.0, 2000.0, 3000.0]
duration: 3.0
heatmap: min_tip_margin
