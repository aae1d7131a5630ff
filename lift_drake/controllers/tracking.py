"""A controller that follows a planned motion: PD (optionally PID) on the
error from the plan, plus the minimal model's inverse dynamics along it.

    F_c = F_ff(t) - k_p (s - s_ref(t)) - k_d (s' - s_ref'(t)) - k_i xi

F_ff is the force the minimal model (eqs. 47-59) needs to follow the plan
exactly, s_ref the plan through the kinematics, both computed from the
plan's h, h', h'' at each evaluation (``plans.PlanReference``).
Unlike the paper's PD on the error from the *final* position, the feedback
only corrects deviations from the motion, so the force stays near what
the motion itself needs. The gains default to the paper's pole placement
(eqs. 72-75) about theta_e; xi integrates s - s_ref with back-calculation
anti-windup (``anti_windup.AntiWindupIntegrator_``) against the drive's
limits.

Blocks: the plan Drake's C++ TrajectorySource and SymbolicVectorSystem
(``plans.PlanReference``: the trajectory in the system, the feedforward's
load mass in the context, both set by ``SetParameters``), the PD a
one-layer linear ``MultilayerPerceptron`` (gains in the context), the
integrator a LeafSystem with its gains in the context.
"""

import math
import typing
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (Adder, Gain, MatrixGain,
                                        MultilayerPerceptron,
                                        PerceptronActivationType)

from lift_drake.controllers import LiftController
from lift_drake.controllers.anti_windup import AntiWindupIntegrator
from lift_drake.controllers.plans import (PlanReference, SCurveLimits,
                                          s_curve_plan, smoothstep_plan)
from lift_drake.design import feedback_gains
from lift_drake.errors import UserError, check_choice
from lift_drake.parameters import LiftParameters, check_nonnegative

PLANS = ("s_curve", "smoothstep")


@dataclass
class TrackingConfig:
    """The tracking controller's settings (scenario field ``tracking``)."""

    plan: str = "s_curve"
    """'s_curve' (jerk-limited, from ``limits``) or 'smoothstep' (the
    paper's eq. 8 shape over T_a = lift.control.actuation_time)."""
    limits: SCurveLimits = field(default_factory=SCurveLimits)
    """The platform's speed, acceleration and jerk limits (s_curve)."""
    integral_gain: float = 0.0
    """k_i (N/(m s)); 0: PD only."""
    back_calculation_time: float = math.inf
    """T_t (s) of the anti-windup; inf: no anti-windup."""
    model_load_mass: typing.Optional[float] = None
    """The load mass (kg) the feedforward's inverse dynamics assume;
    None: the lift's actual ``lift.inertia.load_mass`` (a payload known
    exactly). A lift tuned for a payload range feeds forward one nominal
    mass and leaves the rest to the feedback."""

    def validate(self, prefix: str = "tracking") -> "TrackingConfig":
        check_choice(f"{prefix}.plan", self.plan, PLANS)
        self.limits.validate(f"{prefix}.limits")
        if not self.integral_gain >= 0:
            raise UserError(f"{prefix}.integral_gain = "
                            f"{self.integral_gain!r} is invalid: must be >= 0")
        if self.model_load_mass is not None:
            check_nonnegative(f"{prefix}.model_load_mass",
                              self.model_load_mass)
        if not self.back_calculation_time > 0:
            raise UserError(
                f"{prefix}.back_calculation_time = "
                f"{self.back_calculation_time!r} is invalid: must be > 0 "
                "(inf for no anti-windup)")
        return self


def platform_plan(lift: LiftParameters, config: TrackingConfig):
    """The platform's planned h(t) from h_0 to h_e."""
    h_0, h_e = lift.physical.initial_height, lift.physical.final_height
    if config.plan == "smoothstep":
        return smoothstep_plan(h_0, h_e, lift.control.actuation_time)
    return s_curve_plan(h_0, h_e, config.limits)


class PlanFollower(LiftController):
    """A controller that follows the platform plan of ``scenario.tracking``
    (``platform_plan``) in a ``PlanReference`` as ``_plan``, which a
    safety cutout can hold (``LiftController.hold_motion``)."""

    follows_plan = True

    @classmethod
    def motion_plan(cls, scenario):
        return platform_plan(scenario.lift, scenario.tracking)


class TrackingController(Diagram, PlanFollower):
    """See the module docstring. Ports: inputs ``actuator_state`` and
    ``limited_command`` (the command through the actuator's saturation,
    for the anti-windup; wire the controller's own ``control_force`` when
    there is no actuator model); outputs ``control_force`` and the logged
    ``feedforward_force``, ``feedback_force``, ``integral_force``,
    ``reference_position``."""

    logged_outputs = ("feedforward_force", "feedback_force",
                      "integral_force", "reference_position")
    feedback_inputs = ("limited_command",)

    def __init__(self, lift: LiftParameters, config: TrackingConfig):
        Diagram.__init__(self)
        self.config = config.validate()
        builder = DiagramBuilder()
        self._plan = builder.AddNamedSystem(
            "plan", PlanReference(lift, platform_plan(lift, config)))
        negate = builder.AddNamedSystem("negate_reference", Gain(-1.0, 2))
        error = builder.AddNamedSystem("error", Adder(2, 2))
        self._pd = builder.AddNamedSystem("pd_law", MultilayerPerceptron(
            [2, 1], PerceptronActivationType.kIdentity))
        position_error = builder.AddNamedSystem(
            "position_error", MatrixGain(np.array([[1.0, 0.0]])))
        reference_position = builder.AddNamedSystem(
            "reference_position", MatrixGain(np.array([[1.0, 0.0]])))
        self._integral = builder.AddNamedSystem(
            "integral", AntiWindupIntegrator(config.integral_gain,
                                             config.back_calculation_time))
        total = builder.AddNamedSystem("control_sum", Adder(3, 1))
        reference = self._plan.GetOutputPort("reference_state")
        feedforward = self._plan.GetOutputPort("feedforward_force")
        builder.Connect(reference, negate.get_input_port())
        builder.Connect(negate.get_output_port(), error.get_input_port(1))
        builder.Connect(reference, reference_position.get_input_port())
        builder.Connect(error.get_output_port(), self._pd.get_input_port())
        builder.Connect(error.get_output_port(),
                        position_error.get_input_port())
        builder.Connect(position_error.get_output_port(),
                        self._integral.GetInputPort("error"))
        builder.Connect(total.get_output_port(),
                        self._integral.GetInputPort("command"))
        for k, source in enumerate((feedforward,
                                    self._pd.get_output_port(),
                                    self._integral.get_output_port())):
            builder.Connect(source, total.get_input_port(k))
        builder.ExportInput(error.get_input_port(0), "actuator_state")
        builder.ExportInput(self._integral.GetInputPort("limited_command"),
                            "limited_command")
        builder.ExportOutput(total.get_output_port(), "control_force")
        builder.ExportOutput(feedforward, "feedforward_force")
        builder.ExportOutput(self._pd.get_output_port(), "feedback_force")
        builder.ExportOutput(self._integral.get_output_port(),
                             "integral_force")
        builder.ExportOutput(reference_position.get_output_port(),
                             "reference_position")
        builder.BuildInto(self)
        self.set_name("tracking_controller")

    @classmethod
    def check_scenario(cls, scenario) -> None:
        scenario.tracking.validate()

    @classmethod
    def from_scenario(cls, scenario) -> "TrackingController":
        return cls(scenario.lift, scenario.tracking)

    @classmethod
    def linear_gains(cls, lift: LiftParameters) -> tuple[float, float]:
        return feedback_gains(lift)

    def reference_end(self, lift: LiftParameters) -> float:
        return platform_plan(lift, self.config).end_time()

    def SetParameters(self, context, lift: LiftParameters,
                      scenario=None) -> None:
        # The plan follows the lift's heights and T_a, the feedforward's
        # load mass the lift's (or the one it assumes).
        assumed = self.config.model_load_mass
        self._plan.set_plan(context, platform_plan(lift, self.config),
                            lift.inertia.load_mass if assumed is None
                            else assumed)
        k_p, k_d = self.linear_gains(lift)
        own = self._pd.GetMyMutableContextFromRoot(context)
        self._pd.SetWeights(own, 0, np.array([[-k_p, -k_d]]))
        self._pd.SetBiases(own, 0, np.array([0.0]))
        integral = self._integral.GetMyMutableContextFromRoot(context)
        integral.get_mutable_numeric_parameter(0).SetFromVector(
            [self.config.integral_gain, self.config.back_calculation_time])


class DrivePlanController(PlanFollower):
    """What the controllers of a drive's own command share (the valve
    controller, the speed controller): the platform plan of
    ``scenario.tracking`` in a ``PlanReference`` (``self._plan``), a law
    (``self._law``) whose numeric parameters the drive gives
    (``law_parameters``), and no force feedback of their own on the
    actuated coordinate (the drive closes the loop)."""

    @staticmethod
    def law_parameters(scenario) -> np.ndarray:
        """The law's numeric parameters for ``scenario``."""
        raise NotImplementedError

    @classmethod
    def from_scenario(cls, scenario):
        return cls(scenario)

    @classmethod
    def linear_gains(cls, lift: LiftParameters) -> tuple[float, float]:
        """No force on the actuated coordinate from the controller itself
        (the oil or the screw holds it): the lift's own loop for the step
        bounds."""
        return 0.0, 0.0

    def reference_end(self, lift: LiftParameters) -> float:
        return platform_plan(lift, self._tracking).end_time()

    def SetParameters(self, context, lift: LiftParameters,
                      scenario=None) -> None:
        self._plan.set_plan(context, platform_plan(lift, self._tracking),
                            lift.inertia.load_mass)
        if scenario is not None:
            self._law.GetMyMutableContextFromRoot(context) \
                .get_mutable_numeric_parameter(0).SetFromVector(
                    self.law_parameters(scenario))

    def law_values(self, context) -> np.ndarray:
        """The law's numeric parameters in ``context`` (a root context),
        as ``SetParameters`` wrote them."""
        return self._law.GetMyContextFromRoot(context) \
            .get_numeric_parameter(0).CopyToVector()
