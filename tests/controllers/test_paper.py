import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Variable
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Linearize, SymbolicVectorSystem

from lift_drake.controllers.paper import (EquilibriumForceController,
                                          PaperController, PdFeedback,
                                          PdFeedback_, SmoothstepFeedforward,
                                          SmoothstepFeedforward_, smoothstep)
from lift_drake.design import (design_summary, feedback_gains, final_force,
                               initial_force)
from lift_drake.errors import UserError
from lift_drake.models.minimal import MinimalLiftModel
from lift_drake.parameters import LiftParameterError
from lift_drake.scalars import stateless_laws

F0, FE, TA = -1.0934e5, -1.8726e4, 2.5


def feedforward_at(system, t):
    context = system.CreateDefaultContext()
    context.SetTime(t)
    return system.get_output_port().Eval(context)[0]


def test_feedforward_eq61_values():
    ff = SmoothstepFeedforward(F0, FE, TA)
    for t in (0.0, 0.3, 1.25, 2.0, 2.4999):
        tau = t / TA
        expected = F0 + (3 * tau**2 - 2 * tau**3) * (FE - F0)
        assert feedforward_at(ff, t) == pytest.approx(expected, rel=1e-15)
    assert feedforward_at(ff, 0.0) == F0
    assert feedforward_at(ff, TA / 2) == pytest.approx((F0 + FE) / 2)
    for t in (TA, 3.0, 10.0):
        assert feedforward_at(ff, t) == FE          # the switch at T_a


def test_feedforward_end_slopes_are_zero():
    """dF_a/dt = 6 tau (1 - tau) (F_e - F_0) / T_a: zero at both ends, by
    automatic differentiation through the AutoDiffXd instantiation."""
    ff = SmoothstepFeedforward(F0, FE, TA).ToAutoDiffXd()
    context = ff.CreateDefaultContext()

    def slope(t):
        context.SetTime(AutoDiffXd(t, [1.0]))
        return ff.get_output_port().Eval(context)[0].derivatives()[0]

    assert slope(0.0) == 0.0
    assert slope(TA - 1e-9) == pytest.approx(0.0, abs=1e-3)
    assert slope(TA) == 0.0
    tau = 0.4
    assert slope(tau * TA) == pytest.approx(
        6 * tau * (1 - tau) * (FE - F0) / TA, rel=1e-12)


def test_feedforward_symbolic():
    ff = SmoothstepFeedforward(F0, FE, TA).ToSymbolic()
    context = ff.CreateDefaultContext()
    t = Variable("t")
    context.SetTime(t)
    expression = ff.get_output_port().Eval(context)[0]
    for value in (0.5, 2.0, 4.0):
        assert expression.Evaluate({t: value}) == pytest.approx(
            feedforward_at(SmoothstepFeedforward(F0, FE, TA), value))


def test_feedback_eq63():
    k_c, sigma_c, s_e = 1.3082e6, 1.6099e5, 0.6633
    fb = PdFeedback(k_c, sigma_c, s_e)
    context = fb.CreateDefaultContext()
    for s, s_dot in ((1.162, 0.0), (0.7, -0.3), (s_e, 0.0), (0.5, 0.2)):
        fb.get_input_port().FixValue(context, [s, s_dot])
        expected = -k_c * (s - s_e) - sigma_c * s_dot
        assert fb.get_output_port().Eval(context)[0] == pytest.approx(
            expected, rel=1e-15, abs=1e-9)


def test_scalar_types_supported():
    for template, args in ((SmoothstepFeedforward_, (F0, FE, TA)),
                           (PdFeedback_, (1.0, 2.0, 0.5))):
        system = template[float](*args)
        assert system.ToAutoDiffXd() is not None
        assert system.ToSymbolic() is not None


def test_bad_controller_parameters():
    with pytest.raises(LiftParameterError, match="actuation_time = 0"):
        SmoothstepFeedforward(F0, FE, 0.0)
    with pytest.raises(LiftParameterError, match="proportional_gain = -1"):
        PdFeedback(-1.0, 0.0, 0.5)


def test_smoothstep():
    assert smoothstep(0.0) == 0.0 and smoothstep(1.0) == 1.0
    assert smoothstep(0.5) == 0.5 and smoothstep(7.0) == 1.0


def test_whole_minimal_diagram_linearizes_to_designed_poles(paper):
    from lift_drake.diagram import build_diagram
    from lift_drake.scenario import Scenario

    built = build_diagram(Scenario(model="minimal"))
    context = built.create_context()
    context.SetTime(10.0)
    built.model.SetRestState(context, paper.physical.final_height)
    linear = Linearize(built.diagram, context,
                       equilibrium_check_tolerance=1e-6)
    poles = np.sort_complex(np.linalg.eigvals(linear.A()).astype(complex))
    np.testing.assert_allclose(
        poles, design_summary(paper).linearization.poles, rtol=1e-9)


def test_controller_switched_off(paper):
    builder = DiagramBuilder()
    controller = builder.AddSystem(EquilibriumForceController(paper))
    model = builder.AddSystem(MinimalLiftModel(paper))
    builder.Connect(model.GetOutputPort("actuator_state"),
                    controller.GetInputPort("actuator_state"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    model.SetRestState(context, 0.5)
    for t in (0.0, 1.0, 5.0):
        context.SetTime(t)
        total = controller.GetOutputPort("control_force").Eval(
            controller.GetMyContextFromRoot(context))[0]
        assert total == pytest.approx(final_force(paper))
    assert initial_force(paper) != final_force(paper)
    assert EquilibriumForceController.start_height(paper) == \
        paper.physical.final_height


def _controller(paper, implementation):
    """'stateless': the default ('auto') as a diagram without continuous
    state builds it (the SAP plant's)."""
    if implementation == "stateless":
        with stateless_laws(1e-3):
            return PaperController(paper, "auto")
    return PaperController(paper, implementation)


def test_auto_blocks_are_cpp_only_where_the_diagram_is_discrete(paper):
    with stateless_laws(1e-3):
        discrete = PaperController(paper)
    continuous = PaperController(paper)
    for block in (discrete.feedforward, discrete.feedback):
        assert isinstance(block, SymbolicVectorSystem)
        assert block.num_continuous_states() == 0
    assert isinstance(continuous.feedforward, SmoothstepFeedforward_[float])
    assert isinstance(continuous.feedback, PdFeedback_[float])


@pytest.mark.parametrize("implementation",
                         ["stateless", "leaf_systems", "primitives"])
def test_parameters_live_in_the_context(paper, implementation):
    """SetParameters writes F_0, F_e, T_a, k_c, sigma_c, s_e; two contexts
    of one controller hold different gains (the PD law's parameters are
    numeric parameters of the context in both builds; the LeafSystem
    feedforward's too)."""
    controller = _controller(paper, implementation)
    first, second = (controller.CreateDefaultContext() for _ in range(2))
    controller.SetParameters(first, paper)
    heavy = paper.__class__()
    heavy.inertia.load_mass = 3000.0
    heavy.control.proportional_gain = 2.0e6
    heavy.control.derivative_gain = 1.0e5
    controller.SetParameters(second, heavy)
    expected = {id(first): paper, id(second): heavy}
    for context in (first, second):
        lift = expected[id(context)]
        ff, fb = controller.GetParameters(context)
        # The primitive feedforward is a TrajectorySource, whose trajectory
        # Drake keeps in the system: every context sees the last one set.
        ff_lift = heavy if implementation == "primitives" else lift
        np.testing.assert_allclose(ff[:2], [initial_force(ff_lift),
                                            final_force(ff_lift)],
                                   rtol=1e-15)
        np.testing.assert_allclose(fb, [*feedback_gains(lift), lift.s_e],
                                   rtol=1e-12)
    port = controller.GetInputPort("actuator_state")
    for context in (first, second):
        port.FixValue(context, [0.8, 0.1])
    forces = [controller.GetOutputPort("feedback_force").Eval(c)[0]
              for c in (first, second)]
    k_c, sigma_c = feedback_gains(paper)
    assert forces[0] == pytest.approx(-k_c * (0.8 - paper.s_e)
                                      - sigma_c * 0.1, rel=1e-12)
    assert forces[1] == pytest.approx(-2.0e6 * (0.8 - paper.s_e)
                                      - 1.0e5 * 0.1, rel=1e-12)


@pytest.mark.parametrize("implementation", ["stateless", "primitives"])
def test_cpp_blocks_match_leaf_systems(paper, implementation):
    leaf, prim = (_controller(paper, name) for name
                  in ("leaf_systems", implementation))
    c1, c2 = leaf.CreateDefaultContext(), prim.CreateDefaultContext()
    for controller, context in ((leaf, c1), (prim, c2)):
        controller.SetParameters(context, paper)
    for t in np.linspace(0.0, 4.0, 41):
        for s, s_dot in ((1.16, 0.0), (0.7, -0.3)):
            for controller, context in ((leaf, c1), (prim, c2)):
                context.SetTime(t)
                controller.GetInputPort("actuator_state").FixValue(
                    context, [s, s_dot])
            for name in ("feedforward_force", "feedback_force",
                         "control_force"):
                # The cubic Hermite segment is the smoothstep and the
                # perceptron the PD law: round-off only. The symbolic
                # blocks evaluate the very expressions of the laws the
                # LeafSystems call: the same operations, the same bits.
                expected = leaf.GetOutputPort(name).Eval(c1)[0]
                value = prim.GetOutputPort(name).Eval(c2)[0]
                if implementation == "stateless":
                    assert value == expected
                else:
                    assert value == pytest.approx(expected, rel=1e-12,
                                                  abs=1e-6)


def test_unknown_implementation(paper):
    with pytest.raises(UserError, match="controller_blocks = 'cpp'"):
        PaperController(paper, implementation="cpp")
