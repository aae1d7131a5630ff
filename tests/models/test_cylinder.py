"""A cylinder actuator (``lift.actuator``) in the minimal model: its
kinematics, statics and loop against the geometry and the closed form."""

import math

import numpy as np
import pytest

from lift_drake.design import (equilibrium_force, feedback_gains,
                               linearize_at)
from lift_drake.errors import UserError
from lift_drake.scenario import load_scenario

G, D = np.array([0.9, 0.0]), 0.6     # scenarios/A1_cylinder.yaml


@pytest.fixture(scope="module")
def lift():
    return load_scenario("A1_cylinder").lift


def _length(theta):
    """|P - G| from the pins, P = D (cos, sin) on bar OB."""
    return float(np.linalg.norm(D * np.array([math.cos(theta),
                                              math.sin(theta)]) - G))


@pytest.mark.parametrize("theta", [0.26, 0.6, 0.98])
def test_kinematics_against_the_pins(lift, theta):
    """l, dl/dtheta and d2l/dtheta2 against central differences of the
    pins' distance (step 1e-5: errors ~1e-10 and ~1e-6 relative)."""
    a, d = lift.actuator, 1e-5
    length, rate = a.kinematics(lift, theta)
    assert length == pytest.approx(_length(theta), rel=1e-14)
    assert rate == pytest.approx(
        (_length(theta + d) - _length(theta - d)) / (2 * d), rel=1e-8)
    assert a.jacobian_rate(lift, theta) == pytest.approx(
        (_length(theta + d) - 2 * _length(theta) + _length(theta - d))
        / d**2, rel=1e-4)


@pytest.mark.parametrize("height", [0.3, 0.6, 1.0])
def test_statics_by_virtual_work(lift, height):
    """F dl = dU: the cylinder's holding force at each height (eq. 39 in
    its coordinate), and the minimal model at rest under it."""
    from lift_drake.models import make_model

    theta, d = lift.theta_of_height(height), 1e-6
    U = lambda t: lift.m_e * lift.g * lift.L * math.sin(t)  # noqa: E731
    force = (U(theta + d) - U(theta - d)) / (_length(theta + d)
                                             - _length(theta - d))
    assert equilibrium_force(lift, theta) == pytest.approx(force, rel=1e-8)
    model = make_model(load_scenario("A1_cylinder"))
    context = model.CreateDefaultContext()
    model.SetRestState(context, height)
    model.GetInputPort("control_force").FixValue(
        context, [equilibrium_force(lift, theta)])
    assert abs(model.RestAccelerations(context)[0]) < 1e-9


def test_loop_through_linearize(lift):
    """The PD on the cylinder's length, gains designed for 5 Hz and xi = 2
    in its coordinate: Drake's Linearize gives the designed poles, the
    roller's (the same f_n and xi)."""
    from lift_drake.analysis import analyze_loop

    loop = analyze_loop(load_scenario("A1_cylinder"))
    expected = linearize_at(lift, lift.theta_e, *feedback_gains(lift))
    np.testing.assert_allclose(loop.poles, expected.poles, rtol=1e-9)
    roller = linearize_at(load_scenario("A1").lift, lift.theta_e,
                          *feedback_gains(load_scenario("A1").lift))
    np.testing.assert_allclose(loop.poles, roller.poles, rtol=1e-9)


@pytest.mark.parametrize("controller", ["feedforward_feedback", "tracking"])
def test_cylinder_runs(controller):
    from lift_drake.simulation import simulate

    run = simulate(load_scenario("A1_cylinder").replace(
        controller=controller, duration=6.0))
    assert abs(run["h"][-1] - 1.0) < 1e-6
    assert run["actuator_position"][-1] == pytest.approx(_length(
        run.scenario.lift.theta_e), rel=1e-6)
    if controller == "tracking":
        error = run["actuator_position"] - run["reference_position"]
        assert np.sqrt(np.mean(error**2)) < 1e-4


@pytest.mark.parametrize("changes, match", [
    ({"base_pin": [0.0, 1.0]}, "the cylinder shortens as the lift rises"),
    ({"closed_length": 0.4}, "actuator.closed_length = 0.4 m is invalid: "
     "the stroke from h_0 to h_e needs l from 0.3526"),
    ({"open_length": 0.7}, "actuator.open_length = 0.7 m is invalid"),
    ({"bar_pin_distance": 2.0}, "bar_pin_distance = 2.0 is invalid: must "
     "lie in \\(0, L\\]"),
    ({"type": "winch"}, "actuator.type = 'winch' is invalid"),
])
def test_bad_cylinders(changes, match):
    lift = load_scenario("A1_cylinder").lift
    for key, value in changes.items():
        setattr(lift.actuator, key, value)
    with pytest.raises(UserError, match=match):
        lift.validate()


def test_a_model_that_builds_no_cylinder_refuses_it(monkeypatch):
    # Every shipped model builds a cylinder; a model declaring it cannot
    # (``LiftModel.actuator_types``) refuses one in one line.
    from lift_drake.models.plant import PlantLiftModel

    monkeypatch.setattr(PlantLiftModel, "actuator_types", ("roller",))
    with pytest.raises(UserError, match="lift.actuator.type = 'cylinder' is "
                       "invalid for model 'plant', which builds roller: use "
                       "minimal"):
        load_scenario("A1_cylinder").replace(model="plant").validate()


@pytest.mark.parametrize("stages", [1, 2, 3])
def test_force_is_largest_at_the_bottom_of_the_stroke(stages):
    """The cylinder's mechanical advantage: F(theta) = m_e g L cos(theta)
    / (dl/dtheta), with the closed-form lever dl/dtheta = d (x_G
    sin(theta) - z_G cos(theta)) / l of the pins (z_G = 0 here: it
    vanishes as the bar lies flat), falls from h_0 to h_e; eq. (39)'s
    generalization gives it to round-off."""
    from lift_drake.design import equilibrium_force_at_height
    from lift_drake.sizing import with_stages

    lift = with_stages(load_scenario("N3_cylinder").lift, stages)
    (x_G, z_G), d = lift.actuator.base_pin, lift.actuator.bar_pin_distance

    def closed_form(height):
        theta = math.asin(height / (stages * lift.L))
        length = math.hypot(d * math.cos(theta) - x_G,
                            d * math.sin(theta) - z_G)
        lever = d * (x_G * math.sin(theta) - z_G * math.cos(theta)) / length
        return lift.m_e * lift.g * lift.L * math.cos(theta) / lever

    heights = np.linspace(lift.physical.initial_height,
                          lift.physical.final_height, 8)
    forces = [equilibrium_force_at_height(lift, h) for h in heights]
    np.testing.assert_allclose(forces, [closed_form(h) for h in heights],
                               rtol=1e-12)
    assert np.all(np.diff(forces) < 0)          # falls all the way up
    assert forces[0] > 2.5 * forces[-1]         # 2.7 x for these pins
