"""The model contract (lift_drake.models), checked on every registered
model: adding a model to the registry adds it here with no other edit."""

import numpy as np
import pytest

from lift_drake.design import equilibrium_force_at_height
from lift_drake.diagram import build_diagram
from lift_drake.errors import UserError
from lift_drake.models import (ACTUATOR_STATE_NAMES, LIFT_STATE_NAMES,
                               MODELS, model_class)
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate

NAMES = MODELS.names()
HEIGHTS = (0.3, 0.65, 1.0)


def standalone(name):
    scenario = load_scenario("B1").replace(model=name)
    model = model_class(name).from_scenario(scenario)
    return scenario, model, model.CreateDefaultContext()


@pytest.mark.parametrize("name", NAMES)
def test_ports(name):
    _, model, _ = standalone(name)
    assert model.GetInputPort("control_force").size() == 1
    assert model.GetOutputPort("lift_state").size() == len(LIFT_STATE_NAMES)
    assert model.GetOutputPort("actuator_state").size() == \
        len(ACTUATOR_STATE_NAMES)
    for port, columns in model.extra_outputs.items():
        assert model.GetOutputPort(port).size() == len(columns)


@pytest.mark.parametrize("name", NAMES)
def test_default_state_is_a_valid_rest_state(name, paper):
    _, model, context = standalone(name)
    model.GetInputPort("control_force").FixValue(context, [0.0])
    state = model.GetOutputPort("lift_state").Eval(context)
    # h at h_0, kinematics consistent (Section 4.1), at rest.
    assert state[2] == pytest.approx(paper.physical.initial_height,
                                     abs=1e-12)
    assert state[4] == pytest.approx(paper.s_0, abs=1e-12)
    assert np.all(state[[1, 3, 5]] == 0)
    assert model.residual_at_rest(context) <= model.rest_tolerance


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("height", HEIGHTS)
def test_rest_state_and_statics(name, height, paper):
    _, model, context = standalone(name)
    model.SetRestState(context, height)
    state = model.GetOutputPort("lift_state").Eval(context)
    theta = paper.theta_of_height(height)
    np.testing.assert_allclose(
        state, [theta, 0, height, 0, paper.L * np.cos(theta), 0],
        atol=1e-12)
    np.testing.assert_allclose(
        model.GetOutputPort("actuator_state").Eval(context), state[4:],
        atol=1e-12)
    assert model.residual_at_rest(context) <= model.rest_tolerance
    # Eq. (39): the holding force leaves every coordinate at rest, a 1 %
    # error does not. Rigid-body round-off: accelerations of order
    # 1e-12 x (g / L ~ 10 rad/s^2) against > 1e-3 for the 1 % error.
    force = equilibrium_force_at_height(paper, height)
    port = model.GetInputPort("control_force")
    port.FixValue(context, [force])
    held = np.abs(model.RestAccelerations(context)).max()
    port.FixValue(context, [1.01 * force])
    pushed = np.abs(model.RestAccelerations(context)).max()
    assert held < 1e-9
    assert pushed > 1e-3


@pytest.fixture(scope="module")
def b1_minimal():
    return simulate(load_scenario("B1").replace(model="minimal"))


@pytest.mark.parametrize("name", NAMES)
def test_b1_agrees_with_the_minimal_model(name, b1_minimal):
    run = simulate(load_scenario("B1").replace(model=name))
    assert np.array_equal(run.time, b1_minimal.time)
    difference = np.abs(run["h"] - b1_minimal["h"]).max()
    assert difference <= model_class(name).agreement_tolerance
    # Every signal is recorded at every sample, and finite.
    for signal in run.signals.values():
        assert signal.shape[0] == len(run.time)
        assert np.all(np.isfinite(signal))
    assert run.columns[:7] == ["t", *LIFT_STATE_NAMES]


@pytest.mark.parametrize("blocks", ["auto", "leaf_systems", "primitives"])
@pytest.mark.parametrize("name", NAMES)
def test_one_diagram_many_contexts(name, blocks):
    """Three gain pairs and two load masses on one built diagram, by the
    context only, give the same runs as fresh builds: the same arithmetic
    on the same numbers, so equal to round-off (1e-12 relative)."""
    base = load_scenario("B1").replace(model=name, duration=0.1,
                                       controller_blocks=blocks)
    built = build_diagram(base)
    cases = []
    for k_c, sigma_c in ((1.3e6, 1.6e5), (6.5e5, 8e4), (3.9e6, 6.4e5)):
        case = base.replace()
        case.lift.control.proportional_gain = k_c
        case.lift.control.derivative_gain = sigma_c
        cases.append(case)
    for load in (500.0, 3000.0):
        case = base.replace()
        case.lift.inertia.load_mass = load
        cases.append(case)
    finals = set()
    for case in cases:
        reused = simulate(case, lift_diagram=built)
        fresh = simulate(case)
        for signal in fresh.signals:
            np.testing.assert_allclose(reused.signals[signal],
                                       fresh.signals[signal], rtol=1e-12,
                                       atol=1e-12)
        finals.add(round(float(fresh["h"][-1]), 9))
    assert len(finals) == len(cases)     # each case really is different


def test_structural_change_needs_a_new_diagram():
    base = load_scenario("A1")
    built = build_diagram(base)
    longer = base.replace()
    longer.lift.geometry.bar_length = 1.5
    with pytest.raises(UserError, match="lift.geometry.bar_length"):
        built.create_context(longer)
    with pytest.raises(UserError, match="in model"):
        built.create_context(base.replace(model="plant"))
