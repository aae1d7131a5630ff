"""The speed controller's position gain (controllers.speed)."""

import math

import pytest

from lift_drake.controllers.speed import position_gain, speed_bandwidth
from lift_drake.errors import UserError
from lift_drake.scenario import load_scenario


def test_the_position_gain_is_a_fraction_of_the_speed_loop_unless_given():
    """Unset, k_x = bandwidth_fraction k_p K_t / J_e, J_e the rotor's
    inertia with the lift's reflected to it at h_e (N3_electric's speed
    loop: k_p = 2 A s/rad, K_t = 1.5 N m/A); a given position_gain is
    used as it is."""
    scenario = load_scenario("N3_electric")
    assert position_gain(scenario) == 6.9
    scenario.speed_tracking.position_gain = None
    electric = scenario.drive.electric
    bandwidth = speed_bandwidth(scenario)
    # J_e > J alone: the loop is slower than the bare rotor's 300 1/s.
    assert bandwidth < electric.speed_gain * electric.torque_constant \
        / electric.rotor_inertia
    assert position_gain(scenario) == pytest.approx(0.1 * bandwidth,
                                                    rel=1e-15)
    scenario.speed_tracking.bandwidth_fraction = 0.025
    assert position_gain(scenario) == pytest.approx(0.025 * bandwidth,
                                                    rel=1e-15)
    assert math.isfinite(bandwidth) and bandwidth > 0


@pytest.mark.parametrize("field, value", [("bandwidth_fraction", 0.0),
                                          ("position_gain", -1.0)])
def test_bad_speed_tracking_values_are_refused_in_one_line(field, value):
    scenario = load_scenario("N3_electric")
    setattr(scenario.speed_tracking, field, value)
    with pytest.raises(UserError, match=f"speed_tracking.{field} = "
                       f"{value!r} is invalid"):
        scenario.validate()
