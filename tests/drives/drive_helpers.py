"""What the drives' tests share: a drive and the minimal model under a
constant command, at rest to start with."""

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from lift_drake.design import equilibrium_force_at_height
from lift_drake.drives import make_drive
from lift_drake.models import make_model


def harness(scenario, command: float, height: float, period=0.01):
    """The minimal model and the drive under a constant valve command, at
    rest at ``height`` (the drive holding it): (diagram, context, lift
    log, drive log, model, drive)."""
    builder = DiagramBuilder()
    model = builder.AddSystem(make_model(scenario))
    drive = builder.AddSystem(make_drive(scenario))
    source = builder.AddSystem(ConstantVectorSource([command]))
    builder.Connect(source.get_output_port(), drive.GetInputPort("command"))
    builder.Connect(model.GetOutputPort("actuator_state"),
                    drive.GetInputPort("actuator_state"))
    builder.Connect(drive.GetOutputPort("control_force"),
                    model.GetInputPort("control_force"))
    lift = LogVectorOutput(model.GetOutputPort("lift_state"), builder,
                           period)
    state = LogVectorOutput(drive.GetOutputPort("drive_state"), builder,
                            period)
    actuator = LogVectorOutput(model.GetOutputPort("actuator_state"),
                               builder, period)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    model.SetLiftParameters(context, scenario.lift)
    model.SetRestState(context, height)
    drive.SetParameters(context, scenario)
    drive.SetRestState(context, scenario, height,
                       equilibrium_force_at_height(scenario.lift, height))
    logs = {"lift": lift, "drive": state, "actuator": actuator}
    return diagram, context, logs


def run(scenario, command, height, duration, accuracy=1e-8):
    diagram, context, logs = harness(scenario, command, height)
    simulator = Simulator(diagram, context)
    simulator.get_mutable_integrator().set_target_accuracy(accuracy)
    simulator.AdvanceTo(duration)
    found = {name: log.FindLog(context) for name, log in logs.items()}
    return found["lift"].sample_times(), {
        name: log.data() for name, log in found.items()}
