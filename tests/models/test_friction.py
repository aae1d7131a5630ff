"""Coulomb friction on the roller guides (``parameters.Friction``), in
every model: the dead band of the static hold and the energy balance."""

import math

import numpy as np
import pytest

from lift_drake.models import MODELS
from lift_drake.design import equivalent_inertia
from lift_drake.scenario import load_scenario

F_C = 500.0          # N per guide: the band is 4 F_C = 2000 N either way
EPSILON = 1e-3       # m/s: explicit enough for the SAP plant's 1 ms steps
HEIGHT = 0.6


def _with_friction(model_name: str):
    """B1 on ``model_name`` with the guides' Coulomb friction F_C."""
    scenario = load_scenario("B1").replace(model=model_name)
    scenario.lift.friction.coulomb = F_C
    scenario.lift.friction.regularization = EPSILON
    return scenario


@pytest.mark.parametrize("model", MODELS.names())
def test_static_hold_has_a_dead_band_of_4_F_C(model, rest_drift):
    """Inside the band (0.8 of 4 F_C off eq. 39) the regularized friction
    lets the lift creep at s' = eps atanh(0.8) = 1.1 mm/s (closed form of
    4 F_C tanh(s'/eps) = 0.8 x 4 F_C); outside (1.2 of it) the 400 N left
    over accelerate it: s = (400 N / m_eff) t^2 / 2 with m_eff =
    I_e / (L sin theta)^2 (eq. 48), 3.3 cm in 1 s."""
    lift = load_scenario("B1").lift
    theta = lift.theta_of_height(HEIGHT)
    m_eff = equivalent_inertia(lift, theta) / (lift.L * math.sin(theta))**2
    creep = EPSILON * math.atanh(0.8)
    scenario = _with_friction(model)
    inside = rest_drift(scenario, HEIGHT, 0.8 * 4 * F_C)
    outside = rest_drift(scenario, HEIGHT, 1.2 * 4 * F_C)
    assert inside < 1.5 * creep          # the start's transient included
    assert outside > 0.8 * 0.5 * (0.2 * 4 * F_C / m_eff)
    assert outside > 10 * inside


def test_friction_work_closes_the_minimal_models_energy_balance():
    """The tracking controller raises A1's lift with F_C = 500 N per guide
    (eps = 1 cm/s): the actuator's work is the kinetic and potential
    energy gained plus the dampers' and the friction's dissipation,
    integral of 4 F_C tanh(s'/eps) s' dt. Trapezoid sums of 1 ms samples
    of smooth signals: 1e-4 relative of the friction work."""
    from lift_drake.simulation import simulate

    scenario = load_scenario("A1").replace(controller="tracking",
                                           duration=4.0)
    scenario.lift.friction.coulomb = F_C
    scenario.lift.friction.regularization = 1e-2
    run = simulate(scenario.validate())
    lift = scenario.lift
    t, s_dot = run.time, run["s_dot"]
    theta, theta_dot = run["theta"], run["theta_dot"]

    def integral(y):
        return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))

    work = integral(run["control_force"] * s_dot)
    inertia = np.array([equivalent_inertia(lift, th) for th in theta])
    kinetic = 0.5 * inertia * theta_dot**2
    potential = lift.m_e * lift.g * run["h"]
    viscous = integral(lift.sigma_e * s_dot**2)
    friction = integral(4 * F_C * np.tanh(s_dot / 1e-2) * s_dot)
    left = work - (kinetic[-1] - kinetic[0]) - (potential[-1] - potential[0]) \
        - viscous
    assert friction > 0.9 * 4 * F_C * abs(lift.s_e - lift.s_0)
    assert left == pytest.approx(friction, rel=1e-4)
