"""lift_drake: multibody modeling and nonlinear control of pantograph
scissor lifts, built on Drake."""
