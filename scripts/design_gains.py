"""Design the PD gains for another natural frequency and damping ratio
(eqs. 72-75) and check them with Drake's Linearize of the closed loop.

    python scripts/design_gains.py --f-n 3 --xi 0.9
"""

import argparse

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Linearize

from lift_drake.controllers import AddPaperController
from lift_drake.design import design_summary
from lift_drake.minimal_model import MinimalLiftModel
from lift_drake.parameters import LiftParameters

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--f-n", type=float, default=5.0, help="Hz")
parser.add_argument("--xi", type=float, default=2.0)
args = parser.parse_args()

params = LiftParameters()
params.control.natural_frequency = args.f_n
params.control.damping_ratio = args.xi
params.validate()
print(design_summary(params).to_text())

# The same closed loop as a Drake diagram, linearized at theta_e.
builder = DiagramBuilder()
model = builder.AddSystem(MinimalLiftModel(params))
controller = AddPaperController(builder, params)
builder.Connect(model.GetOutputPort("roller_state"),
                controller.feedback.get_input_port())
builder.Connect(controller.total.get_output_port(),
                model.GetInputPort("control_force"))
diagram = builder.Build()
context = diagram.CreateDefaultContext()
context.SetTime(params.control.actuation_time)   # feedforward = F_e
context.SetContinuousState([params.theta_e, 0.0])
poles = np.linalg.eigvals(Linearize(diagram, context).A())
print("Linearize poles:", np.sort_complex(poles.astype(complex)))
