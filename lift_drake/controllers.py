"""The paper's controller as Drake LeafSystems (Sections 2.2, 2.3 and 4.4).

* ``SmoothstepFeedforward``: the quasi-static feedforward F_a(t) of
  eqs. (8)-(10), (61)-(62); no input, output ``feedforward_force``.
* ``PdFeedback``: the error-based PD feedback F_b of eqs. (11)-(13),
  (63)-(64); input ``roller_state`` = [s, s'], output ``feedback_force``.

Both are scalar-type templates (float, AutoDiffXd, Expression), so a closed
loop that contains them can be linearized with ``Linearize`` or analysed
symbolically. ``AddPaperController`` adds both and their sum F_c (eq. 60) to
a DiagramBuilder, the way the paper's Simscape model wires its controller
blocks (Figure 12). It can also build the same two laws from Drake's C++
primitives (``implementation='primitives'``: a TrajectorySource of the
cubic and an AffineSystem), which removes the Python call per evaluation.
"""

from dataclasses import dataclass

import numpy as np

from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression, if_then_else
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import Adder, AffineSystem, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial
from pydrake.systems.scalar_conversion import TemplateSystem

from lift_drake.design import feedback_gains, final_force, initial_force
from lift_drake.parameters import LiftParameters, check_nonnegative, \
    check_positive


def smoothstep(tau):
    """f_u(tau) = 3 tau^2 - 2 tau^3 on [0, 1), 1 after, eq. (8) (tau >= 0);
    tau a float, AutoDiffXd, Expression or numpy array."""
    if isinstance(tau, Expression):
        return if_then_else(tau < 1.0, 3 * tau**2 - 2 * tau**3,
                            Expression(1.0))
    if isinstance(tau, np.ndarray):
        return np.where(tau < 1.0, 3 * tau**2 - 2 * tau**3, 1.0)
    value = tau.value() if isinstance(tau, AutoDiffXd) else tau
    return 3 * tau**2 - 2 * tau**3 if value < 1.0 else 0 * tau + 1.0


@TemplateSystem.define("SmoothstepFeedforward_")
def SmoothstepFeedforward_(T):

    class Impl(LeafSystem_[T]):
        """F_a(t) = F_0 + (3 tau^2 - 2 tau^3)(F_e - F_0) for t < T_a, F_e
        after, tau = t / T_a: eqs. (61)-(62). Starts at F_0 and ends at F_e,
        both with zero slope."""

        def _construct(self, initial_force, final_force, actuation_time,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            check_positive("actuation_time", actuation_time)
            self.initial_force = float(initial_force)
            self.final_force = float(final_force)
            self.actuation_time = float(actuation_time)
            self.DeclareVectorOutputPort("feedforward_force", 1, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.initial_force, other.final_force,
                            other.actuation_time, converter=converter)

        def force(self, t):
            """F_a at time ``t`` (float, AutoDiffXd, Expression or numpy
            array)."""
            tau = t / self.actuation_time
            return self.initial_force + smoothstep(tau) * (
                self.final_force - self.initial_force)

        def _calc(self, context, output):
            output.SetAtIndex(0, self.force(context.get_time()))

    return Impl


@TemplateSystem.define("PdFeedback_")
def PdFeedback_(T):

    class Impl(LeafSystem_[T]):
        """F_b = -k_c (s - s_e) - sigma_c s', eqs. (63)-(64): the PD law on
        the error of the actuated roller from its *final* position s_e."""

        def _construct(self, proportional_gain, derivative_gain,
                       target_position, converter=None):
            LeafSystem_[T].__init__(self, converter)
            check_nonnegative("proportional_gain", proportional_gain)
            check_nonnegative("derivative_gain", derivative_gain)
            self.proportional_gain = float(proportional_gain)
            self.derivative_gain = float(derivative_gain)
            self.target_position = float(target_position)
            self.DeclareVectorInputPort("roller_state", 2)
            self.DeclareVectorOutputPort("feedback_force", 1, self._calc,
                                         prerequisites_of_calc={
                                             self.all_input_ports_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.proportional_gain,
                            other.derivative_gain, other.target_position,
                            converter=converter)

        def force(self, s, s_dot):
            """F_b for roller position ``s`` and speed ``s_dot`` (scalars of
            any supported type, or numpy arrays)."""
            delta = s - self.target_position                       # (64)
            return (-self.proportional_gain * delta
                    - self.derivative_gain * s_dot)                # (63)

        def _calc(self, context, output):
            s, s_dot = self.get_input_port().Eval(context)
            output.SetAtIndex(0, self.force(s, s_dot))

    return Impl


SmoothstepFeedforward = SmoothstepFeedforward_[None]
PdFeedback = PdFeedback_[None]

IMPLEMENTATIONS = ("leaf_systems", "primitives")
"""How AddPaperController builds the blocks: the Python LeafSystems above,
or the same laws from Drake's C++ primitives (faster: no Python call per
evaluation)."""


class _PrimitiveBlock(Diagram):
    """A Drake primitive wrapped with the port names of the LeafSystem it
    stands for, and that LeafSystem's ``force`` method for sampling."""

    def __init__(self, name, system, reference, input_name, output_name):
        super().__init__()
        builder = DiagramBuilder()
        builder.AddNamedSystem(name, system)
        if input_name is not None:
            builder.ExportInput(system.get_input_port(), input_name)
        builder.ExportOutput(system.get_output_port(), output_name)
        builder.BuildInto(self)
        self.force = reference.force


def PrimitiveFeedforward(initial_force, final_force, actuation_time):
    """Eq. (61) as a TrajectorySource: the cubic Hermite segment from F_0 to
    F_e with zero end slopes is exactly F_0 + (3 tau^2 - 2 tau^3) (F_e - F_0),
    and a PiecewisePolynomial holds its end value after T_a."""
    reference = SmoothstepFeedforward(initial_force, final_force,
                                      actuation_time)
    law = PiecewisePolynomial.CubicHermite(
        [0.0, actuation_time], [[initial_force, final_force]], [[0.0, 0.0]])
    return _PrimitiveBlock("smoothstep", TrajectorySource(law), reference,
                           None, "feedforward_force")


def PrimitiveFeedback(proportional_gain, derivative_gain, target_position):
    """Eq. (63) as an AffineSystem: F_b = [-k_c, -sigma_c] [s, s'] + k_c s_e."""
    reference = PdFeedback(proportional_gain, derivative_gain,
                           target_position)
    law = AffineSystem(
        A=np.zeros((0, 0)), B=np.zeros((0, 2)), f0=np.zeros(0),
        C=np.zeros((1, 0)),
        D=[[-proportional_gain, -derivative_gain]],
        y0=[proportional_gain * target_position])
    return _PrimitiveBlock("pd_law", law, reference, "roller_state",
                           "feedback_force")


@dataclass
class ControllerPorts:
    """The controller blocks added by ``AddPaperController``."""

    feedforward: object
    feedback: object
    total: object
    """The Adder; its output is F_c = F_FF + F_FB (eq. 60)."""


def AddPaperController(builder, params: LiftParameters,
                       switched_off: bool = False,
                       implementation: str = "leaf_systems"
                       ) -> ControllerPorts:
    """Adds the feedforward, the PD feedback and their sum (eq. 60) to
    ``builder``, with F_0, F_e, T_a, k_c, sigma_c and s_e from ``params``.
    The caller connects ``feedback.get_input_port()`` to the model's roller
    state and ``total.get_output_port()`` to the model's actuation.

    ``switched_off``: the static test of Section 6.4, the controller "set on
    its constant equilibrium force value": F_FF = F_e throughout and the
    feedback gains zero.

    ``implementation``: one of IMPLEMENTATIONS; both give the same forces
    (to round-off) and ports.
    """
    if implementation not in IMPLEMENTATIONS:
        raise ValueError(f"implementation = {implementation!r} is invalid: "
                         f"must be one of {', '.join(IMPLEMENTATIONS)}")
    feedforward_block, feedback_block = (
        (SmoothstepFeedforward, PdFeedback)
        if implementation == "leaf_systems"
        else (PrimitiveFeedforward, PrimitiveFeedback))
    if switched_off:
        F_start, (k_c, sigma_c) = final_force(params), (0.0, 0.0)
    else:
        F_start, (k_c, sigma_c) = initial_force(params), feedback_gains(params)
    feedforward = builder.AddNamedSystem("feedforward", feedforward_block(
        F_start, final_force(params), params.control.actuation_time))
    feedback = builder.AddNamedSystem(
        "feedback", feedback_block(k_c, sigma_c, params.s_e))
    total = builder.AddNamedSystem("control_sum", Adder(2, 1))
    builder.Connect(feedforward.get_output_port(), total.get_input_port(0))
    builder.Connect(feedback.get_output_port(), total.get_input_port(1))
    return ControllerPorts(feedforward, feedback, total)
