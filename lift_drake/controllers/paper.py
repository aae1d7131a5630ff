"""The paper's controller as Drake systems (Sections 2.2, 2.3 and 4.4).

* ``SmoothstepFeedforward``: the quasi-static feedforward F_a(t) of
  eqs. (8)-(10), (61)-(62); no input, output ``feedforward_force``;
  numeric parameters [F_0, F_e, T_a].
* ``PdFeedback``: the error-based PD feedback F_b of eqs. (11)-(13),
  (63)-(64); input ``actuator_state`` = [s, s'], output ``feedback_force``;
  numeric parameters [k_c, sigma_c, s_e].

Both are scalar-type templates (float, AutoDiffXd, Expression), so a closed
loop that contains them can be linearized with ``Linearize`` or analysed
symbolically. ``PaperController`` is the Diagram of both and their sum F_c
(eq. 60), wired the way the paper's Simscape model wires its controller
blocks (Figure 12). It builds the two laws one of three ways
(``IMPLEMENTATIONS``, the scenario's ``controller_blocks``):

* ``auto`` (the default): in a diagram without continuous state (the SAP
  plant's), ``feedforward_law`` and ``feedback_law`` written with symbolic
  variables and evaluated by Drake's C++ ``SymbolicVectorSystem``: no
  Python call per step, the values numeric parameters of the context, and
  the same floating-point operations as the LeafSystems (case B1's run on
  the SAP plant is the same to the last bit, in 1.6 s instead of 2.1 s);
  in a continuous diagram the two LeafSystems;
* ``leaf_systems``: the two LeafSystems above, in every diagram;
* ``primitives``: a ``TrajectorySource`` of the cubic and a one-layer
  linear ``MultilayerPerceptron``, equal to round-off; the
  TrajectorySource keeps its trajectory in the system, which
  ``SetParameters`` replaces.
"""

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression, Variable, if_then_else
from pydrake.systems.framework import (BasicVector_, Diagram, DiagramBuilder,
                                       LeafSystem_)
from pydrake.systems.primitives import (Adder, MultilayerPerceptron,
                                        PerceptronActivationType,
                                        TrajectorySource)
from pydrake.trajectories import PiecewisePolynomial

from lift_drake.controllers import LiftController
from lift_drake.design import feedback_gains, final_force, initial_force
from lift_drake.errors import check_choice
from lift_drake.parameters import LiftParameters, check_nonnegative, \
    check_positive
from lift_drake.scalars import (laws_are_stateless, symbolic_function,
                                template_system)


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


def feedforward_law(t, initial_force, final_force, actuation_time):
    """F_a(t) = F_0 + f_u(t / T_a) (F_e - F_0), eqs. (61)-(62)."""
    return initial_force + smoothstep(t / actuation_time) * (
        final_force - initial_force)


def feedback_law(s, s_dot, proportional_gain, derivative_gain,
                 target_position):
    """F_b = -k_c (s - s_e) - sigma_c s', eqs. (63)-(64)."""
    return (-proportional_gain * (s - target_position)          # (64)
            - derivative_gain * s_dot)                          # (63)


def _check_feedforward(initial_force, final_force, actuation_time):
    check_positive("actuation_time", actuation_time)


def _check_feedback(proportional_gain, derivative_gain, target_position):
    check_nonnegative("proportional_gain", proportional_gain)
    check_nonnegative("derivative_gain", derivative_gain)


def _parameters(context):
    """The block's parameter vector: Python floats for float (a view's
    numpy scalars make every operation of the law slower), a copy for the
    object arrays of AutoDiffXd and Expression."""
    vector = context.get_numeric_parameter(0)
    try:
        return vector.value().tolist()
    except RuntimeError:      # dtype=object arrays cannot be referenced
        return vector.CopyToVector()


class _ParameterizedBlock:
    """``SetValues`` of a block whose parameters are one numeric vector."""

    def _parameter_vector(self, context):
        return self.GetMyMutableContextFromRoot(
            context).get_mutable_numeric_parameter(0)

    def SetValues(self, context, values) -> None:
        """Writes the block's parameter vector into ``context`` (a root
        context of a diagram holding the block, or the block's own)."""
        self._parameter_vector(context).SetFromVector(values)

    def GetValues(self, context) -> np.ndarray:
        return self._parameter_vector(context).CopyToVector()


@template_system("SmoothstepFeedforward_")
def SmoothstepFeedforward_(T):

    class Impl(LeafSystem_[T], _ParameterizedBlock):
        """F_a(t) = F_0 + (3 tau^2 - 2 tau^3)(F_e - F_0) for t < T_a, F_e
        after, tau = t / T_a: eqs. (61)-(62). Starts at F_0 and ends at F_e,
        both with zero slope. Numeric parameters [F_0, F_e, T_a]."""

        def _construct(self, initial_force, final_force, actuation_time,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            _check_feedforward(initial_force, final_force, actuation_time)
            self.defaults = [float(initial_force), float(final_force),
                             float(actuation_time)]
            self.DeclareNumericParameter(BasicVector_[T](self.defaults))
            self.DeclareVectorOutputPort("feedforward_force", 1, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, *other.defaults, converter=converter)

        def _calc(self, context, output):
            F_0, F_e, T_a = _parameters(context)
            output.SetAtIndex(0, feedforward_law(context.get_time(), F_0,
                                                 F_e, T_a))

    return Impl


@template_system("PdFeedback_")
def PdFeedback_(T):

    class Impl(LeafSystem_[T], _ParameterizedBlock):
        """F_b = -k_c (s - s_e) - sigma_c s', eqs. (63)-(64): the PD law on
        the error of the actuated coordinate from its *final* position s_e.
        Numeric parameters [k_c, sigma_c, s_e]."""

        def _construct(self, proportional_gain, derivative_gain,
                       target_position, converter=None):
            LeafSystem_[T].__init__(self, converter)
            _check_feedback(proportional_gain, derivative_gain,
                            target_position)
            self.defaults = [float(proportional_gain),
                             float(derivative_gain), float(target_position)]
            self.DeclareNumericParameter(BasicVector_[T](self.defaults))
            self._state = self.DeclareVectorInputPort("actuator_state", 2)
            self.DeclareVectorOutputPort("feedback_force", 1, self._calc,
                                         prerequisites_of_calc={
                                             self.all_input_ports_ticket(),
                                             self.all_parameters_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, *other.defaults, converter=converter)

        def _calc(self, context, output):
            s, s_dot = self._state.Eval(context)
            k_c, sigma_c, s_e = _parameters(context)
            output.SetAtIndex(0, feedback_law(s, s_dot, k_c, sigma_c, s_e))

    return Impl


SmoothstepFeedforward = SmoothstepFeedforward_[None]
PdFeedback = PdFeedback_[None]


@dataclass
class Block:
    """A controller block as PaperController adds it: the Drake system and
    how to write and read its parameter vector in a (root) context."""

    system: object
    set_values: Callable
    get_values: Callable
    batch: Callable
    """(context, times (N,), inputs (N, k) or None) -> the block's output
    at each sample (N,), from the block's parameters in ``context``: what
    its port gives, without a Python call per sample."""


def LeafFeedforward(initial_force, final_force, actuation_time) -> Block:
    system = SmoothstepFeedforward(initial_force, final_force,
                                   actuation_time)
    return Block(system, system.SetValues, system.GetValues,
                 lambda context, times, inputs: feedforward_law(
                     times, *system.GetValues(context)))


def LeafFeedback(proportional_gain, derivative_gain, target_position):
    system = PdFeedback(proportional_gain, derivative_gain, target_position)
    return Block(system, system.SetValues, system.GetValues,
                 lambda context, times, inputs: feedback_law(
                     inputs[:, 0], inputs[:, 1], *system.GetValues(context)))


def _cubic(initial_force, final_force, actuation_time):
    return PiecewisePolynomial.CubicHermite(
        [0.0, actuation_time], [[initial_force, final_force]], [[0.0, 0.0]])


def PrimitiveFeedforward(initial_force, final_force, actuation_time):
    """Eq. (61) as Drake's C++ TrajectorySource: the cubic Hermite segment
    from F_0 to F_e with zero end slopes is exactly F_0 + (3 tau^2 -
    2 tau^3) (F_e - F_0), and a PiecewisePolynomial holds its end value
    after T_a. Drake keeps a TrajectorySource's trajectory in the system,
    not in the context: writing [F_0, F_e, T_a] replaces it (every context
    of the diagram then sees the new values)."""
    values = [float(initial_force), float(final_force), float(actuation_time)]
    _check_feedforward(*values)
    trajectory = [_cubic(*values)]
    system = TrajectorySource(trajectory[0])

    def set_values(context, new_values):
        _check_feedforward(*new_values)
        values[:] = map(float, new_values)
        trajectory[0] = _cubic(*values)
        system.UpdateTrajectory(trajectory[0])

    return Block(system, set_values, lambda context: np.array(values),
                 lambda context, times, inputs:
                 trajectory[0].vector_values(times)[0])


def PrimitiveFeedback(proportional_gain, derivative_gain, target_position):
    """Eq. (63) as Drake's C++ MultilayerPerceptron of one linear layer,
    F_b = [-k_c, -sigma_c] [s, s'] + k_c s_e, whose weights and bias are
    numeric parameters of the context."""
    _check_feedback(proportional_gain, derivative_gain, target_position)
    system = MultilayerPerceptron([2, 1], PerceptronActivationType.kIdentity)

    def set_values(context, values):
        k_c, sigma_c, s_e = values
        own = system.GetMyMutableContextFromRoot(context)
        system.SetWeights(own, 0, np.array([[-k_c, -sigma_c]]))
        system.SetBiases(own, 0, np.array([k_c * s_e]))

    def get_values(context):
        own = system.GetMyMutableContextFromRoot(context)
        W, b = system.GetWeights(own, 0), system.GetBiases(own, 0)
        k_c = -W[0, 0]
        return np.array([k_c, -W[0, 1], b[0] / k_c if k_c else math.nan])

    def batch(context, times, inputs):
        own = system.GetMyContextFromRoot(context)
        return inputs @ system.GetWeights(own, 0)[0] \
            + system.GetBiases(own, 0)[0]

    # The perceptron's default weights are zero (Drake's model vector
    # cannot be changed): a context gets the law's gains from
    # PaperController.SetParameters, as LiftDiagram.create_context does.
    return Block(system, set_values, get_values, batch)


def _symbolic_block(system, law) -> Block:
    """A block of one of Drake's C++ SymbolicVectorSystems: its parameter
    vector in the context (numeric parameter 0); ``law(times, inputs,
    *values)`` its output on many samples."""

    def own(context):
        return system.GetMyMutableContextFromRoot(context) \
            .get_mutable_numeric_parameter(0)

    return Block(system,
                 lambda context, values: own(context).SetFromVector(values),
                 lambda context: own(context).CopyToVector(),
                 lambda context, times, inputs: law(
                     times, inputs, *own(context).CopyToVector()))


def SymbolicFeedforward(initial_force, final_force, actuation_time):
    """Eq. (61) as a C++ SymbolicVectorSystem of time (no Python per
    evaluation), [F_0, F_e, T_a] numeric parameters of the context."""
    _check_feedforward(initial_force, final_force, actuation_time)
    t = Variable("t")
    p = [Variable(n) for n in ("F_0", "F_e", "T_a")]
    system = symbolic_function([], [feedforward_law(t, *p)], p, time=t)
    return _symbolic_block(system, lambda times, inputs, *values:
                           feedforward_law(times, *values))


def SymbolicFeedback(proportional_gain, derivative_gain, target_position):
    """Eq. (63) as a C++ SymbolicVectorSystem of [s, s'], [k_c, sigma_c,
    s_e] numeric parameters of the context."""
    _check_feedback(proportional_gain, derivative_gain, target_position)
    u = [Variable("s"), Variable("s_dot")]
    p = [Variable(n) for n in ("k_c", "sigma_c", "s_e")]
    system = symbolic_function(u, [feedback_law(*u, *p)], p)
    return _symbolic_block(system, lambda times, inputs, *values:
                           feedback_law(inputs[:, 0], inputs[:, 1], *values))


IMPLEMENTATIONS = {"auto": None,
                   "leaf_systems": (LeafFeedforward, LeafFeedback),
                   "primitives": (PrimitiveFeedforward, PrimitiveFeedback)}
"""How PaperController builds its blocks: 'auto' (the default) the laws
above as Drake's C++ SymbolicVectorSystems where the diagram has no
continuous state (``scalars.stateless_laws``: the SAP plant's; no Python
call per step, the same floating-point operations as the LeafSystems) and
the LeafSystems elsewhere (a stateless SymbolicVectorSystem cannot be in a
continuous diagram, and one with a constant state would add a zero pole
to every linearization); or always the Python LeafSystems; or Drake's C++
TrajectorySource and MultilayerPerceptron. All give the same forces (the
last to round-off) and ports."""


def _blocks(implementation: str):
    if implementation == "auto":
        return ((SymbolicFeedforward, SymbolicFeedback)
                if laws_are_stateless()
                else IMPLEMENTATIONS["leaf_systems"])
    return IMPLEMENTATIONS[implementation]


class PaperController(Diagram, LiftController):
    """F_c = F_FF + F_FB (eq. 60): the smoothstep feedforward from F_0 to
    F_e over T_a and the PD feedback on s - s_e, with F_0, F_e, T_a, k_c,
    sigma_c and s_e from the lift's parameters (Tables 3 and 10).

    Ports: input ``actuator_state``; outputs ``control_force``,
    ``feedforward_force``, ``feedback_force``. Subsystems ``feedforward``,
    ``feedback`` and ``control_sum``."""

    logged_outputs = ("feedforward_force", "feedback_force")
    peak_force_advice = (
        "the paper's PD regulates to h_e from t = 0 (its T_a shapes only "
        "the feedforward); the tracking controller (controller: tracking) "
        "follows a planned motion instead")
    batched_outputs = ("feedforward_force", "feedback_force",
                       "control_force")

    def __init__(self, lift: LiftParameters,
                 implementation: str = "auto"):
        Diagram.__init__(self)
        check_choice("controller_blocks", implementation, IMPLEMENTATIONS)
        feedforward_block, feedback_block = _blocks(implementation)
        ff_values, fb_values = self.parameter_values(lift)
        builder = DiagramBuilder()
        self.blocks = (feedforward_block(*ff_values),
                       feedback_block(*fb_values))
        self.feedforward = builder.AddNamedSystem(
            "feedforward", self.blocks[0].system)
        self.feedback = builder.AddNamedSystem(
            "feedback", self.blocks[1].system)
        total = builder.AddNamedSystem("control_sum", Adder(2, 1))
        builder.Connect(self.feedforward.get_output_port(),
                        total.get_input_port(0))
        builder.Connect(self.feedback.get_output_port(),
                        total.get_input_port(1))
        builder.ExportInput(self.feedback.get_input_port(), "actuator_state")
        builder.ExportOutput(total.get_output_port(), "control_force")
        builder.ExportOutput(self.feedforward.get_output_port(),
                             "feedforward_force")
        builder.ExportOutput(self.feedback.get_output_port(),
                             "feedback_force")
        builder.BuildInto(self)
        self.set_name("controller")

    @classmethod
    def check_scenario(cls, scenario) -> None:
        check_choice("controller_blocks", scenario.controller_blocks,
                     IMPLEMENTATIONS)

    @classmethod
    def from_scenario(cls, scenario) -> "PaperController":
        return cls(scenario.lift, scenario.controller_blocks)

    @classmethod
    def parameter_values(cls, lift: LiftParameters):
        """([F_0, F_e, T_a], [k_c, sigma_c, s_e]) for ``lift``: eq. (39)
        at h_0 and h_e, Table 3's T_a, the gains in force (eqs. 72-75 or
        Table 10) and s_e (Section 4.1)."""
        k_c, sigma_c = cls.linear_gains(lift)
        return ([initial_force(lift), final_force(lift),
                 lift.control.actuation_time],
                [k_c, sigma_c, lift.actuator_final])

    @classmethod
    def linear_gains(cls, lift: LiftParameters) -> tuple[float, float]:
        return feedback_gains(lift)

    def SetParameters(self, context, lift: LiftParameters,
                      scenario=None) -> None:
        for block, values in zip(self.blocks, self.parameter_values(lift)):
            block.set_values(context, values)

    def batch_outputs(self, context, times, signals) -> dict:
        """Every output at ``times`` (N,) for the recorded actuator
        states (N, 2) there, from the blocks' parameters in ``context``:
        each block's own law (``Block.batch``), all samples at once."""
        feedforward = self.blocks[0].batch(context, times, None)
        feedback = self.blocks[1].batch(context, times,
                                        signals["actuator_state"])
        return {"feedforward_force": feedforward[:, None],
                "feedback_force": feedback[:, None],
                "control_force": (feedforward + feedback)[:, None]}

    def GetParameters(self, context) -> tuple[np.ndarray, np.ndarray]:
        """([F_0, F_e, T_a], [k_c, sigma_c, s_e]) in ``context``."""
        return tuple(block.get_values(context) for block in self.blocks)


class EquilibriumForceController(PaperController):
    """The static test of Section 6.4: the paper's controller "set on its
    constant equilibrium force value", F_FF = F_e throughout and the
    feedback gains zero; a run starts at rest at h_e."""

    @classmethod
    def parameter_values(cls, lift: LiftParameters):
        F_e = final_force(lift)
        return ([F_e, F_e, lift.control.actuation_time],
                [0.0, 0.0, lift.actuator_final])

    @classmethod
    def linear_gains(cls, lift: LiftParameters) -> tuple[float, float]:
        return 0.0, 0.0

    @classmethod
    def start_height(cls, lift: LiftParameters) -> float:
        return lift.physical.final_height
