"""Assembly of the closed-loop diagram around any model (Figure 12).

    feedforward ──┐
                  ├─ control_sum ── F_c ──> model (minimal, plant, redundant)
    feedback ─────┘                           │
       ^───────────── roller_state [s, s'] ───┘

``build_diagram(scenario)`` wires the paper's controller blocks to the model
the scenario names. For the discrete plant it also logs, every output
period, the plant state and the forces F_FF, F_FB, F_c (the lift state
[theta, theta', h, h', s, s'] is computed from the logged plant states
afterwards; the plant's ``lift_state`` system gives it as a port). The
continuous models are not logged: a logger's
periodic publish would cap the integrator's step at the output period, so
``lift_drake.simulation`` samples their dense output instead.
"""

from dataclasses import dataclass, field

import numpy as np

from pydrake.lcm import DrakeLcm
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput
from pydrake.visualization import ApplyVisualizationConfig, VisualizationConfig

from lift_drake.controllers import AddPaperController
from lift_drake.mechanism import paper_mechanism
from lift_drake.minimal_model import MinimalLiftModel, lift_states_from_states
from lift_drake.plant import (AddLiftPlant, AddRollerStateOutput, LiftPlant,
                              LiftStateObserver)
from lift_drake.redundant_model import RedundantLiftModel
from lift_drake.scenario import Scenario


@dataclass
class LiftDiagram:
    """A built closed loop and the handles needed to run and read it."""

    diagram: object
    scenario: Scenario
    loggers: dict = field(default_factory=dict)
    """VectorLogSinks of the plant by signal: plant_state,
    feedforward_force, feedback_force, control_force."""
    lift_plant: LiftPlant | None = None
    model: object = None
    """The continuous model's subsystem (None for the plant)."""
    controller: object = None
    """The ControllerPorts of the paper's controller."""
    lcm: object = None
    """The in-memory DrakeLcm of the visualization: the diagram keeps a
    raw pointer to it, so it must live as long as the diagram."""

    def create_context(self):
        """A context at the scenario's start: at rest at its start height,
        all loops closed, t = 0."""
        context = self.diagram.CreateDefaultContext()
        height = self.scenario.start_height
        if self.lift_plant is not None:
            plant_context = self.lift_plant.plant.GetMyContextFromRoot(context)
            self.lift_plant.set_height(plant_context, height)
        elif self.scenario.model == "minimal":
            self.model.GetMyContextFromRoot(context).SetContinuousState(
                [self.scenario.lift.theta_of_height(height), 0.0])
        else:   # the redundant model starts from its mechanism's q_0
            self.model.GetMyContextFromRoot(context).SetContinuousState(
                np.concatenate([self.model.q0,
                                np.zeros(self.model.formulation.n_q)]))
        return context

    def lift_states_from_states(self, states) -> np.ndarray:
        """The continuous model's lift_state for rows of its state."""
        if self.scenario.model == "minimal":
            return lift_states_from_states(self.scenario.lift, states)
        return self.model.lift_states_from_states(states)


def build_diagram(scenario: Scenario, meshcat=None) -> LiftDiagram:
    """Builds the closed-loop diagram of ``scenario`` (validated first).

    ``meshcat``: a ``pydrake.geometry.Meshcat`` to draw the plant in, used
    with ``scenario.visualization`` (a default VisualizationConfig if that is
    None); ignored by the continuous models, which have no geometry.
    """
    scenario.validate()
    params = scenario.lift
    builder = DiagramBuilder()
    result = LiftDiagram(diagram=None, scenario=scenario)

    controller = result.controller = AddPaperController(
        builder, params,
        switched_off=scenario.controller == "equilibrium_force",
        implementation=scenario.controller_blocks)
    period = scenario.output_period

    if scenario.model in ("minimal", "redundant"):
        if scenario.model == "minimal":
            model = MinimalLiftModel(params)
        else:
            model = RedundantLiftModel(
                paper_mechanism(params, scenario.start_height),
                method=scenario.redundant_method)
        model = builder.AddNamedSystem(f"{scenario.model}_model", model)
        control_input = model.GetInputPort("control_force")
        roller_state = model.GetOutputPort("roller_state")
        result.model = model
    else:
        lift = AddLiftPlant(builder, params, scenario.plant)
        control_input = lift.plant.get_actuation_input_port()
        roller_state = AddRollerStateOutput(builder, lift).get_output_port()
        observer = builder.AddNamedSystem("lift_state",
                                          LiftStateObserver(lift))
        builder.Connect(lift.plant.get_state_output_port(),
                        observer.get_input_port())
        result.lift_plant = lift
        result.loggers["plant_state"] = LogVectorOutput(
            lift.plant.get_state_output_port(), builder, period)
        for name, system in (("feedforward_force", controller.feedforward),
                             ("feedback_force", controller.feedback),
                             ("control_force", controller.total)):
            result.loggers[name] = LogVectorOutput(
                system.get_output_port(), builder, period)
        if meshcat is not None or scenario.visualization is not None:
            result.lcm = DrakeLcm("memq://lift_drake")
            ApplyVisualizationConfig(
                scenario.visualization or VisualizationConfig(), builder,
                plant=lift.plant, scene_graph=lift.scene_graph,
                meshcat=meshcat, lcm=result.lcm)

    builder.Connect(roller_state, controller.feedback.get_input_port())
    builder.Connect(controller.total.get_output_port(), control_input)

    for name, logger in result.loggers.items():
        logger.set_name(f"log_{name}")
    result.diagram = builder.Build()
    result.diagram.set_name(f"lift_{scenario.model}_{scenario.name}")
    return result


def diagram_graphviz(lift_diagram: LiftDiagram) -> str:
    """The diagram's Graphviz source (Drake's GetGraphvizString), depth 1:
    the controller blocks, the model and the loggers (our Figure 12)."""
    return lift_diagram.diagram.GetGraphvizString(max_depth=1)
