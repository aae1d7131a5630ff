# Section 6.4, preliminary dynamic test: the controller on with its default
# parameters (Table 3), the lift at rest at h_0.
name: dynamic
description: "Section 6.4 dynamic test: default controller, start at h_0"
model: minimal
