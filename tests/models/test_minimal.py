import math

import numpy as np
import pytest
from pydrake.symbolic import Variable, sin
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (Linearize, LogVectorOutput,
                                        SymbolicVectorSystem)

from lift_drake.controllers.paper import PaperController
from lift_drake.design import design_summary
from lift_drake.models.minimal import (MinimalLiftModel,
                                      minimal_model_expressions)


def eq58_acceleration(p, theta, theta_dot, F_c):
    """Eqs. (48), (56)-(59) typed in again, independently of the model."""
    L, g = 1.2, 9.807
    m_p, m_l, m_b, m_r, I_zz_b = 848.88, 2000.0, 14.148, 0.741, 1.702
    m_w = m_p + m_l
    m_e = m_p + m_l + 2 * m_b + 2 * m_r
    m_v = m_r - m_w / 2
    sigma_e = 4 * 100.0
    I_e = (m_w * L**2 * math.cos(theta)**2 + m_b * L**2 + 4 * I_zz_b
           + 2 * m_r * L**2 * math.sin(theta)**2 + 2 * m_r * L**2)
    f_e = (-m_v * L**2 * math.sin(2 * theta) * theta_dot**2
           - m_e * g * L * math.cos(theta)
           - sigma_e * L**2 * math.sin(theta)**2 * theta_dot
           - F_c * L * math.sin(theta))
    return f_e / I_e


def test_acceleration_matches_eq58_at_random_states(paper):
    model = MinimalLiftModel(paper)
    context = model.CreateDefaultContext()
    rng = np.random.default_rng(58)
    for _ in range(50):
        theta = rng.uniform(0.05, 1.5)
        theta_dot = rng.uniform(-3, 3)
        F_c = rng.uniform(-2e5, 2e5)
        model.SetAngle(context, theta, theta_dot)
        model.GetInputPort("control_force").FixValue(context, [F_c])
        xdot = model.EvalTimeDerivatives(context).CopyToVector()
        assert xdot[0] == theta_dot
        expected = eq58_acceleration(paper, theta, theta_dot, F_c)
        # Same formula, different evaluation order: round-off only.
        assert xdot[1] == pytest.approx(expected, rel=1e-12, abs=1e-9)


def test_outputs(paper):
    model = MinimalLiftModel(paper)
    context = model.CreateDefaultContext()
    theta, theta_dot = 0.7, -0.4
    model.SetAngle(context, theta, theta_dot)
    L = paper.L
    expected = [theta, theta_dot, L * math.sin(theta),
                L * math.cos(theta) * theta_dot, L * math.cos(theta),
                -L * math.sin(theta) * theta_dot]
    np.testing.assert_allclose(
        model.GetOutputPort("lift_state").Eval(context), expected, rtol=1e-15)
    np.testing.assert_allclose(
        model.GetOutputPort("state").Eval(context), expected[:2], rtol=1e-15)
    np.testing.assert_allclose(
        model.GetOutputPort("actuator_state").Eval(context), expected[4:],
        rtol=1e-15)


def test_scalar_conversion(paper):
    model = MinimalLiftModel(paper)
    assert model.ToAutoDiffXd() is not None
    symbolic = model.ToSymbolic()
    context = symbolic.CreateDefaultContext()
    theta, theta_dot, F = Variable("th"), Variable("thd"), Variable("F")
    # The state is theta - theta_0 (a valid default), see MinimalLiftModel.
    context.SetContinuousState([theta - paper.theta_0, theta_dot])
    symbolic.GetInputPort("control_force").FixValue(context, [F])
    acc = symbolic.EvalTimeDerivatives(context).CopyToVector()[1]
    value = acc.Evaluate({theta: 0.5, theta_dot: 0.2, F: -3e4})
    assert value == pytest.approx(eq58_acceleration(paper, 0.5, 0.2, -3e4),
                                  rel=1e-12)


def closed_loop(params):
    builder = DiagramBuilder()
    model = builder.AddNamedSystem("model", MinimalLiftModel(params))
    controller = builder.AddSystem(PaperController(params))
    builder.Connect(model.GetOutputPort("actuator_state"),
                    controller.GetInputPort("actuator_state"))
    builder.Connect(controller.GetOutputPort("control_force"),
                    model.GetInputPort("control_force"))
    return builder.Build(), model


@pytest.mark.parametrize("f_n, xi", [(5.0, 2.0), (2.0, 0.3), (8.0, 1.5)])
def test_linearize_gives_designed_poles(paper, f_n, xi):
    # (xi = 1 is avoided: a double root is only defined to sqrt(eps).)
    paper.control.natural_frequency = f_n
    paper.control.damping_ratio = xi
    diagram, model = closed_loop(paper)
    context = diagram.CreateDefaultContext()
    context.SetTime(paper.control.actuation_time + 1.0)  # F_FF = F_e
    model.SetAngle(context, paper.theta_e)
    linear = Linearize(diagram, context, equilibrium_check_tolerance=1e-6)
    poles = np.sort_complex(np.linalg.eigvals(linear.A()).astype(complex))
    closed_form = design_summary(paper).linearization.poles
    np.testing.assert_allclose(poles, closed_form, rtol=1e-9)
    # And the requested f_n, xi come back from the eigenvalues themselves.
    omega_n = math.sqrt(abs(np.prod(poles)))
    assert omega_n / (2 * math.pi) == pytest.approx(f_n, rel=1e-9)
    assert -np.sum(poles).real / (2 * omega_n) == pytest.approx(xi, rel=1e-9)


def test_energy_balance_unforced(paper):
    """T + U + (energy dissipated by the rollers) stays constant with
    F_c = 0 (eq. 53 with the Rayleigh function of eq. 51)."""
    terms = minimal_model_expressions(paper)
    theta, theta_dot = terms.theta, terms.theta_dot
    dissipated = Variable("W")
    L = paper.L
    power = paper.sigma_e * L**2 * sin(theta)**2 * theta_dot**2   # 2 R
    acc = terms.acceleration.Substitute(terms.control_force, 0.0)
    system = SymbolicVectorSystem(state=[theta, theta_dot, dissipated],
                                  dynamics=[theta_dot, acc, power],
                                  output=[terms.kinetic_energy
                                          + terms.potential_energy
                                          + dissipated])
    builder = DiagramBuilder()
    builder.AddSystem(system)
    log = LogVectorOutput(system.get_output_port(), builder, 1e-3)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    context.SetContinuousState([paper.theta_e, 0.0, 0.0])
    simulator = Simulator(diagram, context)
    integrator = simulator.get_mutable_integrator()
    integrator.set_target_accuracy(1e-10)
    simulator.AdvanceTo(0.4)   # the lift collapses from h_e to about h_0
    energy = log.FindLog(context).data()[0]
    final_theta = context.get_continuous_state_vector().GetAtIndex(0)
    assert final_theta < paper.theta_e - 0.3      # it really moved
    # Drift bounded by the integrator's relative accuracy 1e-10 times the
    # energy scale (about 3e4 J), with a factor 10 of margin.
    scale = abs(energy[0])
    assert np.max(np.abs(energy - energy[0])) < 1e-9 * scale


def test_default_state_is_at_rest_at_h0(paper):
    model = MinimalLiftModel(paper)
    context = model.CreateDefaultContext()
    np.testing.assert_allclose(model.GetOutputPort("state").Eval(context),
                               [paper.theta_0, 0.0], rtol=1e-15)
    assert model.GetOutputPort("lift_state").Eval(context)[2] == \
        pytest.approx(paper.physical.initial_height, rel=1e-15)


def test_load_mass_is_a_context_parameter(paper):
    """The acceleration with the load mass set in the context equals that
    of a model built for that load (eq. 58 typed in again, m_l = 1000 kg:
    the built model's expressions take m_l from the context)."""
    model = MinimalLiftModel(paper)
    light = paper.__class__()
    light.inertia.load_mass = 1000.0
    context = model.CreateDefaultContext()
    model.SetLiftParameters(context, light)
    model.SetAngle(context, 0.6, 0.3)
    model.GetInputPort("control_force").FixValue(context, [-5e4])
    fresh = MinimalLiftModel(light)
    fresh_context = fresh.CreateDefaultContext()
    fresh.SetAngle(fresh_context, 0.6, 0.3)
    fresh.GetInputPort("control_force").FixValue(fresh_context, [-5e4])
    a = model.EvalTimeDerivatives(context).CopyToVector()[1]
    b = fresh.EvalTimeDerivatives(fresh_context).CopyToVector()[1]
    # theta_0 is the same for both (the heights are), so the expressions
    # differ only in where m_l enters: round-off.
    assert a == pytest.approx(b, rel=1e-13)
    heavy = MinimalLiftModel(paper)
    heavy_context = heavy.CreateDefaultContext()
    heavy.SetAngle(heavy_context, 0.6, 0.3)
    heavy.GetInputPort("control_force").FixValue(heavy_context, [-5e4])
    assert abs(a - heavy.EvalTimeDerivatives(
        heavy_context).CopyToVector()[1]) > 1.0   # the load really matters
