"""Load sensing by the actuator's force at rest (``lift_drake.load_sensing``):
the estimate inverts eq. (39), its band is the guides' friction dead band
(checked on the minimal model's dynamics), and the threshold window."""

import math

import pytest

from lift_drake.design import equilibrium_force_at_height
from lift_drake.errors import UserError
from lift_drake.load_sensing import (dead_band, estimate_band,
                                     load_estimate, sensing_window)
from lift_drake.scenario import load_scenario

F_C = 500.0          # N per guide
EPSILON = 1e-3       # m/s


@pytest.mark.parametrize("name", ["A1", "A1_cylinder", "N3_cylinder"])
def test_the_estimate_inverts_eq_39(name):
    """The force that holds m at rest gives back m (eq. 39 is affine in
    the payload: exact to round-off, 1e-9 of the rated load)."""
    lift = load_scenario(name).lift
    for height in (lift.physical.initial_height,
                   0.5 * (lift.physical.initial_height
                          + lift.physical.final_height),
                   lift.physical.final_height):
        for mass in (0.0, 800.0, 2500.0):
            lift.inertia.load_mass = mass
            force = equilibrium_force_at_height(lift, height)
            assert load_estimate(lift, height, force) == pytest.approx(
                mass, abs=1e-9 * 2000)


def test_the_band_is_the_dead_band_of_the_dynamics(rest_drift):
    """A cylinder lift (its band is 4 F_C |ds/dtheta| / |dl/dtheta|, not
    the roller's 4 F_C): 0.8 of the band off eq. 39 it creeps at the
    regularized friction's eps atanh(0.8) (the rollers' speed, the
    cylinder's by the kinematics ratio), 1.2 of it accelerates away (more
    than 10 times as far in 1 s); the estimate of a force at the band's
    edge is the payload plus the estimate's band."""
    scenario = load_scenario("A1_cylinder")
    scenario.lift.friction.coulomb = F_C
    scenario.lift.friction.regularization = EPSILON
    scenario = scenario.validate()
    lift, height = scenario.lift, 0.6
    band = dead_band(lift, height)
    theta = lift.theta_of_height(height)
    ratio = abs(lift.actuator.kinematics(lift, theta)[1]) / (
        lift.L * math.sin(theta))
    assert band == pytest.approx(4 * F_C / ratio, rel=1e-12)
    creep = EPSILON * math.atanh(0.8) * ratio
    inside = rest_drift(scenario, height, 0.8 * band)
    outside = rest_drift(scenario, height, 1.2 * band)
    assert inside < 1.5 * creep           # the start's transient included
    assert outside > 10 * inside
    force = equilibrium_force_at_height(lift, height) + band
    assert load_estimate(lift, height, force) - lift.inertia.load_mass == \
        pytest.approx(estimate_band(lift, height), rel=1e-9)


def test_one_threshold_meets_the_window_only_if_the_band_allows():
    """Without friction the estimate is exact: any threshold in (rated,
    1.2 rated) works. With 100 N per guide the paper's lift estimates
    within +-400 N / f_1, 11 kg at h_0 to 61 kg at h_e (where a kilogram
    takes the least force): a threshold fits
    for a 2000 kg rating (above 2061, below 2339 kg), not for 200 kg
    (above 261 but below 179 kg); with 500 N (53-307 kg) not for 2000 kg
    either."""
    lift = load_scenario("A1").lift
    exact = sensing_window(lift, 2000.0)
    assert exact.feasible and exact.band.max() == 0.0
    assert (exact.lowest, exact.highest) == (2000.0, pytest.approx(2400.0))
    lift.friction.coulomb = 100.0
    wide = sensing_window(lift, 2000.0)
    assert wide.feasible
    assert wide.lowest == pytest.approx(2000.0 + wide.band.max())
    assert wide.band.max() == pytest.approx(estimate_band(
        lift, lift.physical.final_height))
    assert not sensing_window(lift, 200.0).feasible
    lift.friction.coulomb = F_C
    assert not sensing_window(lift, 2000.0).feasible
    with pytest.raises(UserError, match="trip_factor = 1.0 is invalid"):
        sensing_window(lift, 2000.0, trip_factor=1.0)


def test_the_estimate_in_motion_is_the_plans_inertia():
    """While B1's lift follows the tracking controller's S-curve (0.3 ->
    1.0 m, 0.5 m/s), the estimate from the plan's inverse dynamics
    (``motion_estimates``) is 0 at rest at both ends (1e-9 kg: eq. 39
    inverted) and equals, within 2 % of its largest value, the estimate
    from the force the minimal model's run actually applied, sampled at the
    same times (the feedback's share: the tracking error of a 1e-6
    accuracy run, under 0.1 mm here); it is negative while the plan
    decelerates the platform."""
    import numpy as np

    from lift_drake.controllers.tracking import platform_plan
    from lift_drake.load_sensing import motion_estimates
    from lift_drake.simulation import simulate

    scenario = load_scenario("B1")
    scenario.model = "minimal"
    scenario.controller = "tracking"
    scenario.duration = 2.5
    scenario.output_period = 0.01
    scenario.validate()
    lift = scenario.lift
    plan = platform_plan(lift, scenario.tracking)
    estimates = motion_estimates(lift, plan, points=101)
    assert abs(estimates.error[0]) < 1e-9 and abs(estimates.error[-1]) < 1e-9
    largest = abs(estimates.error[estimates.largest])
    assert largest > 10.0
    result = simulate(scenario)
    force = np.interp(estimates.time, result.time, result.lift_force)
    height = np.interp(estimates.time, result.time, result["h"])
    simulated = np.array([load_estimate(lift, h, f) for h, f in
                          zip(height, force)]) - lift.inertia.load_mass
    assert np.abs(simulated - estimates.error).max() < 0.02 * largest
    decelerating = estimates.time > plan.end_time() - 0.3
    assert (estimates.error[decelerating][:-1] < 0).all()
