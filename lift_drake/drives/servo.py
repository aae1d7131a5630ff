"""The servo drive: a force actuator with limits, between any force
controller and the lift.

``ServoModel_`` (float, AutoDiffXd, Expression): the commanded force
through a saturation |F| <= F_max, a first-order lag of time constant tau
(a hydraulic valve's bandwidth) and a rate limit |F'| <= Fdot_max:

    F' = clamp((clamp(F_cmd, -F_max, F_max) - F) / tau, -Fdot_max, Fdot_max)

Input ``command``; outputs ``control_force`` (the lag's state) and
``limited_command`` (the command through the saturation: what an
anti-windup compares the command with); numeric parameters [F_max,
Fdot_max, tau]. The scenario chooses it with ``drive: {type: servo,
servo: {max_force: ...}}`` (wave 2's ``actuator:``).

Beside a discrete model (``time_step`` > 0, the SAP plant) the force is a
discrete state stepped with the plant, its law solved over the step for
the command held there: F_{n+1} = F_n + (1 - exp(-h / tau)) (F_cmd - F_n)
(the lag's exact step), its change clamped to h Fdot_max (the rate
limit's); unconditionally stable, so no integrator runs between the
plant's steps.
"""

import math
from dataclasses import dataclass

from pydrake.math import exp as drake_exp
from pydrake.systems.framework import BasicVector_, LeafSystem_

from lift_drake.drives import LiftDrive
from lift_drake.parameters import LiftParameterError, check_positive
from lift_drake.scalars import (SteppedOrContinuousState, clamp,
                                template_system)


@dataclass
class ServoConfig:
    """The servo's limits (``drive: {type: servo, servo: {...}}``)."""

    max_force: float = 2.5e5
    """F_max (N): the largest force the actuator can apply."""
    max_force_rate: float = math.inf
    """Fdot_max (N/s): how fast the force can change (inf: no limit)."""
    time_constant: float = 0.01
    """tau (s): the first-order lag of the force behind its command."""

    def validate(self, prefix: str = "drive.servo") -> "ServoConfig":
        check_positive(f"{prefix}.max_force", self.max_force)
        check_positive(f"{prefix}.time_constant", self.time_constant)
        if not (self.max_force_rate > 0):
            raise LiftParameterError(
                f"{prefix}.max_force_rate = {self.max_force_rate!r} is "
                "invalid: must be > 0 (inf for no limit)")
        return self


CONFIG = ServoConfig
"""The settings of the drive (``drives.DriveConfig``'s field ``servo``)."""


@template_system("ServoModel_")
def ServoModel_(T):

    class Impl(LeafSystem_[T], LiftDrive, SteppedOrContinuousState):

        label = "servo"
        command_kind = "force"
        uses_actuator_state = False

        def _construct(self, config: ServoConfig, time_step: float = 0.0,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.config = config.validate()
            # Kept: looking a port up costs as much as evaluating it.
            self._command = self.DeclareVectorInputPort("command", 1)
            self.declare_state(1, time_step, self._step)
            self.DeclareNumericParameter(BasicVector_[T](
                [config.max_force, config.max_force_rate,
                 config.time_constant]))
            # The state is the force in units of F_max: O(1), as the
            # integrator's error control (an absolute 1e-8 at Table 7's
            # accuracy) expects; in newtons it forced 0.2 ms steps.
            self.DeclareVectorOutputPort(
                "control_force", 1, self._applied,
                {self.all_state_ticket(), self.all_parameters_ticket()})
            self.DeclareVectorOutputPort(
                "limited_command", 1, self._limited,
                {self.all_input_ports_ticket(),
                 self.all_parameters_ticket()})

        @classmethod
        def from_scenario(cls, scenario, time_step: float = 0.0):
            return ServoModel(scenario.drive.servo, time_step)

        @classmethod
        def fastest_rate(cls, scenario) -> float:
            return 1.0 / scenario.drive.servo.time_constant

        @classmethod
        def operating_problem(cls, scenario, force: float) -> str:
            limit = scenario.drive.servo.max_force
            if abs(force) < limit:
                return ""
            return (f"drive.servo.max_force = {limit!r} N is below the "
                    f"force that holds the lift at h_e ({abs(force):.6g} N):"
                    " the loop saturates at its operating point")

        @classmethod
        def warnings(cls, scenario, holding: float, where: float) -> list:
            limit = scenario.drive.servo.max_force
            if limit >= holding:
                return []
            return [f"drive.servo.max_force = {limit:g} N is below the "
                    f"force that holds the lift at h = {where:g} m "
                    f"({holding:.4g} N, eq. 39): it cannot hold the lift, "
                    "which will sink"]

        def SetParameters(self, context, scenario) -> None:
            config = scenario.drive.servo
            self.GetMyMutableContextFromRoot(context) \
                .get_mutable_numeric_parameter(0).SetFromVector(
                    [config.max_force, config.max_force_rate,
                     config.time_constant])

        def SetRestState(self, context, scenario, height: float,
                         force: float) -> None:
            """At rest the servo holds the lift: its applied force is
            ``force`` (clamped to |F| <= F_max)."""
            own = self.GetMyMutableContextFromRoot(context)
            F_max = own.get_numeric_parameter(0).CopyToVector()[0]
            self.set_state(own, [clamp(force, -F_max, F_max) / F_max])

        def _state(self, context):
            return self.state_vector(context)[0]

        def _applied(self, context, out):
            F_max = context.get_numeric_parameter(0).CopyToVector()[0]
            out.SetAtIndex(0, F_max * self._state(context))

        def _limited(self, context, out):
            F_max = context.get_numeric_parameter(0).CopyToVector()[0]
            out.SetAtIndex(0, clamp(self._command.Eval(context)[0],
                                    -F_max, F_max))

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.config, other.time_step,
                            converter=converter)

        def DoCalcTimeDerivatives(self, context, derivatives):
            if self.time_step > 0:           # discrete: no states
                return
            F_max, rate_max, tau = \
                context.get_numeric_parameter(0).CopyToVector()
            command = self._command.Eval(context)[0]
            force = F_max * self._state(context)
            rate = clamp((clamp(command, -F_max, F_max) - force) / tau,
                         -rate_max, rate_max)
            derivatives.get_mutable_vector().SetAtIndex(0, rate / F_max)

        def _step(self, context, discrete_state):
            F_max, rate_max, tau = \
                context.get_numeric_parameter(0).CopyToVector()
            h = self.time_step
            command = clamp(self._command.Eval(context)[0],
                            -F_max, F_max)
            force = F_max * self._state(context)
            change = clamp((1.0 - drake_exp(-h / tau)) * (command - force),
                           -h * rate_max, h * rate_max)
            discrete_state.get_mutable_vector().SetAtIndex(
                0, (force + change) / F_max)

    return Impl


ServoModel = ServoModel_[None]
ServoDrive = ServoModel
