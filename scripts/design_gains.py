"""Design the PD gains for another natural frequency and damping ratio
(eqs. 72-75) and check them with Drake's Linearize of the closed loop.

    python scripts/design_gains.py --f-n 3 --xi 0.9
"""

import argparse

import numpy as np
from pydrake.systems.primitives import Linearize

from lift_drake.design import design_summary
from lift_drake.diagram import build_diagram
from lift_drake.parameters import LiftParameters
from lift_drake.scenario import Scenario

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--f-n", type=float, default=5.0, help="Hz")
parser.add_argument("--xi", type=float, default=2.0)
args = parser.parse_args()

params = LiftParameters()
params.control.natural_frequency = args.f_n
params.control.damping_ratio = args.xi
params.validate()
print(design_summary(params).to_text())

# The scenario's closed-loop diagram (minimal model + the paper's blocks),
# linearized by Drake at rest at theta_e after T_a (feedforward = F_e).
closed_loop = build_diagram(Scenario(model="minimal", lift=params))
context = closed_loop.create_context()
context.SetTime(params.control.actuation_time)
closed_loop.model.SetRestState(context, params.physical.final_height)
poles = np.linalg.eigvals(Linearize(closed_loop.diagram, context).A())
print("Linearize poles:", np.sort_complex(poles.astype(complex)))
