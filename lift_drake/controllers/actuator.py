"""An actuator between any controller and the lift, and anti-windup.

``ActuatorModel_`` (float, AutoDiffXd, Expression): the commanded force
through a saturation |F| <= F_max, a first-order lag of time constant tau
(a hydraulic valve's bandwidth) and a rate limit |F'| <= Fdot_max:

    F' = clamp((clamp(F_cmd, -F_max, F_max) - F) / tau, -Fdot_max, Fdot_max)

Input ``command``; outputs ``applied_force`` (the lag's state) and
``limited_command`` (the command through the saturation: what an
anti-windup compares the command with); numeric parameters [F_max,
Fdot_max, tau]. ``diagram.build_diagram`` puts it
between controller and model when the scenario has an ``actuator``.

``AntiWindupIntegrator_``: the integral term of a PID, F_i = -k_i xi, with
back-calculation (Drake's ``Saturation`` has none): while the actuator
saturates, the integrator unwinds,

    xi' = e - (F_limited - F_cmd) / (k_i T_t),

so that F_i' = -k_i e + (F_limited - F_cmd) / T_t, F_limited the command
through the actuator's saturation. T_t = inf turns it off.
"""

import math
from dataclasses import dataclass

from pydrake.symbolic import Expression, max as sym_max, min as sym_min
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from lift_drake.parameters import LiftParameterError, check_positive


@dataclass
class ActuatorConfig:
    """The actuator's limits (scenario field ``actuator``)."""

    max_force: float = 2.5e5
    """F_max (N): the largest force the actuator can apply."""
    max_force_rate: float = math.inf
    """Fdot_max (N/s): how fast the force can change (inf: no limit)."""
    time_constant: float = 0.01
    """tau (s): the first-order lag of the force behind its command."""

    def validate(self, prefix: str = "actuator") -> "ActuatorConfig":
        check_positive(f"{prefix}.max_force", self.max_force)
        check_positive(f"{prefix}.time_constant", self.time_constant)
        if not (self.max_force_rate > 0):
            raise LiftParameterError(
                f"{prefix}.max_force_rate = {self.max_force_rate!r} is "
                "invalid: must be > 0 (inf for no limit)")
        return self


def _value(x) -> float:
    """The number of a float, AutoDiffXd or constant Expression."""
    if isinstance(x, Expression):
        return x.Evaluate()
    return x.value() if hasattr(x, "value") else float(x)


def _clamp(x, low, high):
    """min(max(x, low), high) for float, AutoDiffXd and Expression."""
    if isinstance(x, Expression):
        return sym_min(sym_max(x, low), high)
    return min(max(x, low), high)


@TemplateSystem.define("ActuatorModel_")
def ActuatorModel_(T):

    class Impl(LeafSystem_[T]):

        def _construct(self, config: ActuatorConfig, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.config = config.validate()
            self.DeclareVectorInputPort("command", 1)
            self.DeclareContinuousState(1)
            self.DeclareNumericParameter(BasicVector_[T](
                [config.max_force, config.max_force_rate,
                 config.time_constant]))
            # The state is the force in units of F_max: O(1), as the
            # integrator's error control (an absolute 1e-8 at Table 7's
            # accuracy) expects; in newtons it forced 0.2 ms steps.
            self.DeclareVectorOutputPort(
                "applied_force", 1, self._applied,
                {self.all_state_ticket(), self.all_parameters_ticket()})
            self.DeclareVectorOutputPort(
                "limited_command", 1, self._limited,
                {self.all_input_ports_ticket(),
                 self.all_parameters_ticket()})

        def SetForce(self, context, force: float) -> None:
            """Puts the applied force of this actuator's ``context`` at
            ``force`` (clamped to |F| <= F_max)."""
            F_max = context.get_numeric_parameter(0).CopyToVector()[0]
            context.SetContinuousState(
                [_clamp(force, -F_max, F_max) / F_max])

        def _applied(self, context, out):
            F_max = context.get_numeric_parameter(0).CopyToVector()[0]
            out.SetAtIndex(0, F_max * context.get_continuous_state_vector()[0])

        def _limited(self, context, out):
            F_max = context.get_numeric_parameter(0).CopyToVector()[0]
            out.SetAtIndex(0, _clamp(self.get_input_port().Eval(context)[0],
                                     -F_max, F_max))

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.config, converter=converter)

        def DoCalcTimeDerivatives(self, context, derivatives):
            F_max, rate_max, tau = \
                context.get_numeric_parameter(0).CopyToVector()
            command = self.get_input_port().Eval(context)[0]
            force = F_max * context.get_continuous_state_vector()[0]
            rate = _clamp((_clamp(command, -F_max, F_max) - force) / tau,
                          -rate_max, rate_max)
            derivatives.get_mutable_vector().SetAtIndex(0, rate / F_max)

    return Impl


ActuatorModel = ActuatorModel_[None]


@TemplateSystem.define("AntiWindupIntegrator_")
def AntiWindupIntegrator_(T):

    class Impl(LeafSystem_[T]):
        """Inputs ``error`` (s - s_ref, m), ``command`` and
        ``limited_command`` (N); state xi (m s); output ``integral_force``
        F_i = -k_i xi (N). Numeric parameters [k_i, T_t]."""

        def _construct(self, integral_gain: float,
                       tracking_time: float = math.inf, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if not integral_gain >= 0:
                raise LiftParameterError(
                    f"integral_gain = {integral_gain!r} is invalid: must be "
                    ">= 0")
            if not tracking_time > 0:
                raise LiftParameterError(
                    f"back_calculation_time = {tracking_time!r} is invalid: "
                    "must be > 0 (inf for no anti-windup)")
            self.defaults = (float(integral_gain), float(tracking_time))
            self.DeclareVectorInputPort("error", 1)
            self.DeclareVectorInputPort("command", 1)
            self.DeclareVectorInputPort("limited_command", 1)
            self.DeclareContinuousState(1)
            self.DeclareNumericParameter(BasicVector_[T](list(
                self.defaults)))
            self.DeclareVectorOutputPort(
                "integral_force", 1, self._output,
                {self.all_state_ticket(), self.all_parameters_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, *other.defaults, converter=converter)

        def _output(self, context, out):
            k_i = context.get_numeric_parameter(0).CopyToVector()[0]
            out.SetAtIndex(0, -k_i * context.get_continuous_state_vector()[0])

        def DoCalcTimeDerivatives(self, context, derivatives):
            k_i, T_t = context.get_numeric_parameter(0).CopyToVector()
            error = self.GetInputPort("error").Eval(context)[0]
            excess = (self.GetInputPort("limited_command").Eval(context)[0]
                      - self.GetInputPort("command").Eval(context)[0])
            unwind = 0.0 * excess
            if _value(k_i) > 0 and math.isfinite(_value(T_t)):
                unwind = excess / (k_i * T_t)
            derivatives.get_mutable_vector().SetAtIndex(0, error - unwind)

    return Impl


AntiWindupIntegrator = AntiWindupIntegrator_[None]
