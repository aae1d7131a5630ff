"""Assembly of the closed-loop diagram around either model (Figure 12).

    feedforward ──┐
                  ├─ control_sum ── F_c ──> model (minimal or plant)
    feedback ─────┘                           │
       ^───────────── roller_state [s, s'] ───┘

``build_diagram(scenario)`` wires the paper's controller blocks to the model
the scenario names and logs the lift state [theta, theta', h, h', s, s'] and
the forces F_FF, F_FB, F_c (and, for the plant, its full state).
"""

from dataclasses import dataclass, field

from pydrake.lcm import DrakeLcm
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput
from pydrake.visualization import ApplyVisualizationConfig

from lift_drake.controllers import AddPaperController
from lift_drake.minimal_model import MinimalLiftModel
from lift_drake.plant import (AddLiftPlant, AddRollerStateOutput, LiftPlant,
                              LiftStateObserver)
from lift_drake.scenario import Scenario


@dataclass
class LiftDiagram:
    """A built closed loop and the handles needed to run and read it."""

    diagram: object
    scenario: Scenario
    loggers: dict = field(default_factory=dict)
    """VectorLogSinks by signal: lift_state, feedforward_force,
    feedback_force, control_force (and plant_state for the plant)."""
    lift_plant: LiftPlant | None = None
    model: object = None
    """The minimal model's subsystem (None for the plant)."""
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
        else:
            model_context = self.model.GetMyContextFromRoot(context)
            model_context.SetContinuousState(
                [self.scenario.lift.theta_of_height(height), 0.0])
        return context


def build_diagram(scenario: Scenario, meshcat=None) -> LiftDiagram:
    """Builds the closed-loop diagram of ``scenario`` (validated first).

    ``meshcat``: a ``pydrake.geometry.Meshcat`` to draw the plant in, used
    with ``scenario.visualization`` (a default VisualizationConfig if that is
    None); ignored by the minimal model, which has no geometry.
    """
    scenario.validate()
    params = scenario.lift
    builder = DiagramBuilder()
    result = LiftDiagram(diagram=None, scenario=scenario)

    controller = AddPaperController(
        builder, params,
        switched_off=scenario.controller == "equilibrium_force")
    period = scenario.output_period

    if scenario.model == "minimal":
        model = builder.AddNamedSystem("minimal_model",
                                       MinimalLiftModel(params))
        control_input = model.GetInputPort("control_force")
        roller_state = model.GetOutputPort("roller_state")
        lift_state = model.GetOutputPort("lift_state")
        result.model = model
    else:
        lift = AddLiftPlant(builder, params, scenario.plant)
        control_input = lift.plant.get_actuation_input_port()
        roller_state = AddRollerStateOutput(builder, lift).get_output_port()
        observer = builder.AddNamedSystem("lift_state",
                                          LiftStateObserver(lift))
        builder.Connect(lift.plant.get_state_output_port(),
                        observer.get_input_port())
        lift_state = observer.get_output_port()
        result.lift_plant = lift
        result.loggers["plant_state"] = LogVectorOutput(
            lift.plant.get_state_output_port(), builder, period)
        if meshcat is not None or scenario.visualization is not None:
            from pydrake.visualization import VisualizationConfig

            result.lcm = DrakeLcm("memq://lift_drake")
            ApplyVisualizationConfig(
                scenario.visualization or VisualizationConfig(), builder,
                plant=lift.plant, scene_graph=lift.scene_graph,
                meshcat=meshcat, lcm=result.lcm)

    builder.Connect(roller_state, controller.feedback.get_input_port())
    builder.Connect(controller.total.get_output_port(), control_input)

    result.loggers["lift_state"] = LogVectorOutput(lift_state, builder, period)
    for name, system in (("feedforward_force", controller.feedforward),
                         ("feedback_force", controller.feedback),
                         ("control_force", controller.total)):
        result.loggers[name] = LogVectorOutput(system.get_output_port(),
                                               builder, period)
    for name, logger in result.loggers.items():
        logger.set_name(f"log_{name}")
    result.diagram = builder.Build()
    result.diagram.set_name(f"lift_{scenario.model}_{scenario.name}")
    return result


def diagram_graphviz(lift_diagram: LiftDiagram) -> str:
    """The diagram's Graphviz source (Drake's GetGraphvizString), depth 1:
    the controller blocks, the model and the loggers (our Figure 12)."""
    return lift_diagram.diagram.GetGraphvizString(max_depth=1)
