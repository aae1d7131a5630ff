"""Wire the paper's controller to the minimal model by hand and simulate
(case A1), the way a user composes Drake systems.

    python scripts/simulate_minimal.py --duration 10
"""

import argparse

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from lift_drake.controllers.paper import PaperController
from lift_drake.metrics import maximum_overshoot, settling_time
from lift_drake.models.minimal import MinimalLiftModel
from lift_drake.parameters import LiftParameters

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--duration", type=float, default=10.0)
args = parser.parse_args()

params = LiftParameters()
builder = DiagramBuilder()
model = builder.AddSystem(MinimalLiftModel(params))
controller = builder.AddSystem(PaperController(params))
builder.Connect(model.GetOutputPort("actuator_state"),
                controller.GetInputPort("actuator_state"))
builder.Connect(controller.GetOutputPort("control_force"),
                model.GetInputPort("control_force"))
logger = LogVectorOutput(model.GetOutputPort("lift_state"), builder, 1e-3)
diagram = builder.Build()

# The default context is the model at rest at h_0 and the controller's
# parameters for these lift parameters.
context = diagram.CreateDefaultContext()
simulator = Simulator(diagram, context)
simulator.get_mutable_integrator().set_target_accuracy(1e-8)
simulator.AdvanceTo(args.duration)

log = logger.FindLog(context)
t, h = log.sample_times(), log.data()[2]
h_e = params.physical.final_height
print(f"h(T) = {h[-1]:.9f} m, overshoot {maximum_overshoot(h, h_e):.3f} %, "
      f"settling time {settling_time(t, h, h_e):.4f} s")
