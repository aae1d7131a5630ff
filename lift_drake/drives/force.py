"""The ideal force drive (the default, the paper's): the controller's
force is applied to the actuated coordinate as it is, at any speed, with
nothing between (a ``PassThrough``, Drake's C++: nothing is evaluated in
Python and every result of the paper is unchanged)."""

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import PassThrough

from lift_drake.drives import LiftDrive


class ForceDrive(Diagram, LiftDrive):
    """Ports: input ``command`` (N); outputs ``control_force`` and
    ``limited_command``, both the command."""

    label = "ideal force"
    command_kind = "force"
    uses_actuator_state = False
    applies_command = True

    def __init__(self):
        Diagram.__init__(self)
        builder = DiagramBuilder()
        through = builder.AddNamedSystem("force", PassThrough(1))
        builder.ExportInput(through.get_input_port(), "command")
        builder.ExportOutput(through.get_output_port(), "control_force")
        builder.ExportOutput(through.get_output_port(), "limited_command")
        builder.BuildInto(self)
        self.set_name("force_drive")

    @classmethod
    def from_scenario(cls, scenario, time_step: float = 0.0):
        return cls()
