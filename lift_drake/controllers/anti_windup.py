"""The anti-windup integrator of a PID against a drive's limits.

``AntiWindupIntegrator_``: the integral term of a PID, F_i = -k_i xi, with
back-calculation (Drake's ``Saturation`` has none): while the drive
saturates, the integrator unwinds,

    xi' = e - (F_limited - F_cmd) / (k_i T_t),

so that F_i' = -k_i e + (F_limited - F_cmd) / T_t, F_limited the command
as the drive can follow it (its ``limited_command`` output). T_t = inf
turns it off. Built within ``scalars.stateless_laws(h)`` (a diagram
stepped at h, the SAP plant's) it is a discrete state stepped with the
plant, xi_{n+1} = xi_n + h xi'_n (exact for inputs held over the step, as
the plant's are): no integrator runs between the plant's steps.
"""

import math

from pydrake.systems.framework import BasicVector_, LeafSystem_

from lift_drake.parameters import LiftParameterError
from lift_drake.scalars import (SteppedOrContinuousState, discrete_period,
                                template_system, value_of)


@template_system("AntiWindupIntegrator_")
def AntiWindupIntegrator_(T):

    class Impl(LeafSystem_[T], SteppedOrContinuousState):
        """Inputs ``error`` (s - s_ref, m), ``command`` and
        ``limited_command`` (N); state xi (m s); output ``integral_force``
        F_i = -k_i xi (N). Numeric parameters [k_i, T_t]."""

        def _construct(self, integral_gain: float,
                       tracking_time: float = math.inf,
                       time_step: float | None = None, converter=None):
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
            # Kept: looking a port up costs as much as evaluating it.
            self._error = self.DeclareVectorInputPort("error", 1)
            self._command = self.DeclareVectorInputPort("command", 1)
            self._limited = self.DeclareVectorInputPort("limited_command", 1)
            self.declare_state(1, discrete_period() if time_step is None
                               else time_step, self._step)
            self.DeclareNumericParameter(BasicVector_[T](list(
                self.defaults)))
            self.DeclareVectorOutputPort(
                "integral_force", 1, self._output,
                {self.all_state_ticket(), self.all_parameters_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, *other.defaults, other.time_step,
                            converter=converter)

        def _state(self, context):
            return self.state_vector(context)[0]

        def _output(self, context, out):
            k_i = context.get_numeric_parameter(0).CopyToVector()[0]
            out.SetAtIndex(0, -k_i * self._state(context))

        def _rate(self, context):
            """xi' = e - (F_limited - F_cmd) / (k_i T_t)."""
            k_i, T_t = context.get_numeric_parameter(0).CopyToVector()
            error = self._error.Eval(context)[0]
            excess = (self._limited.Eval(context)[0]
                      - self._command.Eval(context)[0])
            unwind = 0.0 * excess
            if value_of(k_i) > 0 and math.isfinite(value_of(T_t)):
                unwind = excess / (k_i * T_t)
            return error - unwind

        def DoCalcTimeDerivatives(self, context, derivatives):
            if self.time_step == 0:          # else: discrete, no states
                derivatives.get_mutable_vector().SetAtIndex(
                    0, self._rate(context))

        def _step(self, context, discrete_state):
            discrete_state.get_mutable_vector().SetAtIndex(
                0, self._state(context) + self.time_step * self._rate(context))

    return Impl


AntiWindupIntegrator = AntiWindupIntegrator_[None]
