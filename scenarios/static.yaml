# Section 6.4, preliminary static test: the controller switched off and set
# on its constant equilibrium force F_e, the lift at rest at h_e. Open loop
# every equilibrium is unstable (e-folding time about 0.18 s at theta_e,
# docs/modeling.md), so the test runs 1 s, not T_s: over 10 s round-off alone would
# grow by e^55.
name: static
description: "Section 6.4 static test: F_c = F_e, start at h_e"
model: minimal
controller: equilibrium_force
duration: 1.0
