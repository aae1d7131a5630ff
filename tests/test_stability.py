"""Static stability on the chassis (``lift_drake.stability``) against
closed forms: equilibrium of the wheel reactions, the lateral slope at
which the uphill wheels unload, and a moment balance by hand."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from lift_drake.errors import UserError
from lift_drake.mechanism import lift_mechanism
from lift_drake.scenario import load_scenario
from lift_drake.stability import (analyze_stability, convex_hull,
                                  machine_loads, tipping_moments,
                                  wheel_reactions)


def scenario_with(**settings):
    scenario = load_scenario("B1")
    for name, value in settings.items():
        setattr(scenario.stability, name, value)
    return scenario


def test_the_wheel_reactions_balance_every_load():
    """Sloped ground, wind and a manual force: the reactions balance the
    forces normal to the ground and their moments about its x and y axes
    to 1e-9 of the weight (a 3 x 3 solve: round-off)."""
    scenario = scenario_with(slope_longitudinal=3.0, slope_lateral=-2.0)
    loads = machine_loads(scenario, 0.8)
    forces = [*loads.dead, (loads.payload_point[1],
                            loads.payload_mass * loads.unit_weight),
              *loads.wind[3]]
    wheels = np.asarray(scenario.stability.chassis.wheels, float)
    reactions = wheel_reactions(wheels, 5e5, forces)
    force = sum(f for _, f in forces)
    moment = sum(np.cross(p, f) for p, f in forces)
    weight = abs(force[2])
    assert reactions.sum() + force[2] == pytest.approx(0, abs=1e-9 * weight)
    assert (wheels[:, 1] * reactions).sum() + moment[0] == pytest.approx(
        0, abs=1e-9 * weight)
    assert -(wheels[:, 0] * reactions).sum() + moment[1] == pytest.approx(
        0, abs=1e-9 * weight)


def test_the_uphill_wheels_unload_at_the_closed_form_slope():
    """Load centred, no wind, no manual force, the chassis symmetric about
    the machine's centre line: the uphill wheels unload at the lateral
    slope atan((track / 2) / z_cog), z_cog the whole machine's centre of
    gravity above the ground computed here from the bodies' masses and
    poses; and there the tipping margin about the downhill line is 1.
    Found by brentq on the uphill row's reaction (xtol 1e-12 deg): to
    1e-6."""
    scenario = scenario_with(placements=[[0.0, 0.0]], manual_force=0.0,
                             directions=1, heights=1)
    scenario.stability.wind.speed = 0.0
    lift, chassis = scenario.lift, scenario.stability.chassis
    height = lift.physical.initial_height
    masses = [(b.mass, b.position[2] + chassis.deck_height)
              for b in lift_mechanism(lift, height).bodies]
    platform = next(b for b in lift_mechanism(lift, height).bodies
                    if b.name == "platform")
    masses.append((scenario.stability.overload_factor
                   * lift.inertia.load_mass,
                   platform.position[2] + chassis.deck_height))
    masses.append((chassis.mass, chassis.center_of_mass[2]))
    z_cog = sum(m * z for m, z in masses) / sum(m for m, _ in masses)
    track = np.ptp(np.asarray(chassis.wheels)[:, 1])
    expected = math.degrees(math.atan(track / 2 / z_cog))

    uphill = np.asarray(chassis.wheels)[:, 1] == max(
        y for _, y in chassis.wheels)

    def uphill_row(slope):
        """The uphill wheels' reactions together (each alone also carries
        the pitch the machine's centre of gravity 0.1 mm off the wheels'
        centre in x gives)."""
        scenario.stability.slope_lateral = slope
        return analyze_stability(scenario).cases[0].reactions[uphill].sum()

    found = brentq(uphill_row, 1.0, 44.0, xtol=1e-12)
    assert found == pytest.approx(expected, rel=1e-6)
    scenario.stability.slope_lateral = found
    assert analyze_stability(scenario).worst().margin == pytest.approx(
        1.0, rel=1e-6)


def test_a_wind_case_balances_by_hand():
    """Wind and the manual force toward +y, level ground: about the +y
    tipping line (y = y_w) they overturn by q C A z_p + q C s h span z_s +
    F_m z_m, and every weight stabilizes by m g (y_w - y) (the bodies, the
    load, the chassis), to 1e-9."""
    scenario = scenario_with(directions=4, placements=[[0.0, 0.0]])
    config = scenario.stability
    lift = scenario.lift
    height = 0.7
    loads = machine_loads(scenario, height)
    forces = [*loads.dead, (loads.payload_point[0],
                            loads.payload_mass * loads.unit_weight),
              *loads.wind[1]]                # 90 deg: toward +y
    wheels = np.asarray(config.chassis.wheels, float)
    hull = convex_hull(wheels)
    y_w = wheels[:, 1].max()
    edge = next(k for k in range(len(hull))
                if hull[k][1] == y_w and hull[(k + 1) % len(hull)][1] == y_w)
    over, stab = tipping_moments(hull, forces)
    deck = config.chassis.deck_height
    q = 0.5 * config.wind.air_density * config.wind.speed**2 \
        * config.wind.force_coefficient
    span = lift.L * math.cos(lift.theta_of_height(height))
    by_hand_over = (q * config.wind.platform_area
                    * (deck + height + config.rail_height / 2)
                    + q * config.wind.stack_solidity * height * span
                    * (deck + height / 2)
                    + config.manual_force * (deck + height
                                             + config.rail_height))
    bodies = lift_mechanism(lift, height).bodies
    platform = next(b for b in bodies if b.name == "platform")
    weights = [(b.mass, b.position[1]) for b in bodies] + [
        (loads.payload_mass, platform.position[1]),
        (config.chassis.mass, config.chassis.center_of_mass[1])]
    by_hand_stab = sum(m * lift.g * (y_w - y) for m, y in weights)
    assert over[edge] == pytest.approx(by_hand_over, rel=1e-9)
    assert stab[edge] == pytest.approx(by_hand_stab, rel=1e-9)


def test_a_load_outside_the_polygon_limits_the_allowed_load():
    """A placement beyond the front wheels overturns about the front line:
    the allowed load is the closed form (S - O) / (g d) over the overload
    factor there (d the load's distance beyond the line), and a heavier
    rated load is reported as not standing."""
    scenario = scenario_with(placements=[[1.2, 0.0]], directions=1,
                             heights=1, manual_force=0.0)
    scenario.stability.wind.speed = 0.0
    result = analyze_stability(scenario)
    [allowed] = result.allowed_load.values()
    loads = machine_loads(scenario, scenario.lift.physical.initial_height)
    hull = convex_hull(np.asarray(scenario.stability.chassis.wheels, float))
    over, stab = tipping_moments(hull, loads.dead)
    x_front = hull[:, 0].max()
    d = loads.payload_point[0][0] - x_front
    edge = int(np.argmax([min(a[0], b[0]) for a, b in
                          zip(hull, np.roll(hull, -1, axis=0))]))
    expected = (stab[edge] - over[edge]) / (scenario.lift.g * d) \
        / scenario.stability.overload_factor
    assert allowed == pytest.approx(expected, rel=1e-9)
    scenario.lift.inertia.load_mass = 1.05 * allowed
    assert analyze_stability(scenario).worst().margin < 1.0


@pytest.mark.parametrize("settings, message", [
    ({"slope_lateral": 60.0}, "stability.slope_lateral = 60.0 is invalid"),
    ({"directions": 0}, "stability.directions = 0 is invalid"),
    ({"placements": [[0.0]]}, "stability.placements[0] = [0.0] is invalid"),
])
def test_bad_settings_are_one_line_errors(settings, message):
    with pytest.raises(UserError, match=message.replace("[", r"\[")
                       .replace("]", r"\]")):
        scenario_with(**settings).validate()


def test_wheels_on_one_line_are_refused():
    scenario = load_scenario("B1")
    scenario.stability.chassis.wheels = [[0, 0], [1, 0], [2, 0]]
    with pytest.raises(UserError, match="must span an area"):
        scenario.validate()
