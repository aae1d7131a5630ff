# lift-drake sweep: 3 payloads x 5 load offsets across the platform on the
# SAP plant (case B1), 4 s each, the platform tilting on an elastic load
# mount of 2e6 N m/rad: the README's end-to-end example.
name: payload_offset
heatmap: peak_tilt
base: B1
duration: 4.0
fields:
  - path: lift.inertia.load_mass
    values: [0.0, 1000.0, 2000.0]
  - path: lift.load.offset_y
    range: {start: -0.4, stop: 0.4, num: 5}
  - path: lift.load.tilt_stiffness
    values: [2.0e6]
