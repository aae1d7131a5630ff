"""The electric drive against its motor's and screw's constants
(``lift_drake.drives.electric``): the speed at the voltage limit, the
stall force, back-driving through the screw's back efficiency with the
brake released, and the brake holding."""

import numpy as np
import pytest

from drive_helpers import run
from lift_drake.design import equilibrium_force_at_height
from lift_drake.drives.electric import OUTPUT_NAMES
from lift_drake.scenario import load_scenario


def electric_scenario(command="speed", **settings):
    scenario = load_scenario("A1").replace(controller="speed_tracking")
    scenario.drive.type = "electric"
    config = scenario.drive.electric
    config.command = command
    for name, value in settings.items():
        setattr(config, name, value)
    return scenario


def column(name):
    return OUTPUT_NAMES.index(name)


def test_at_the_voltage_limit_the_speed_is_the_motors():
    """Commanded far beyond it, the motor runs where its voltage limit
    leaves it: omega = (V_max - R i) / K_e, the no-load speed V_max / K_e
    less the winding's drop at the current the lift's load takes (to
    1e-6: the current is the voltage limit's own in the drive's law)."""
    scenario = electric_scenario()
    config = scenario.drive.electric
    times, data = run(scenario, 1e4, 0.3, 1.0)
    omega = data["drive"][column("motor_speed")]
    current = data["drive"][column("current")]
    late = times > 0.5
    np.testing.assert_allclose(
        omega[late], (config.max_voltage - config.resistance * current[late])
        / config.torque_constant, rtol=1e-6)
    no_load = config.max_voltage / config.torque_constant
    assert omega[late].max() < no_load
    assert omega[late].min() > 0.95 * no_load
    assert data["lift"][2][-1] > 0.35                  # it raises


@pytest.mark.parametrize("share, rises", [(0.95, True), (1.05, False)])
def test_the_stall_force_is_the_motors_current_limit(share, rises):
    """F_stall = eta_f K_t I_max / r: commanded to raise at 50 rad/s, a
    load 5 % below it is raised; one 5 % above it is not: the current
    stays at its limit and the motor creeps at below 1 % of the command
    (the screw's friction, regularized over omega_eps = 1 rad/s, builds
    up only with a little speed)."""
    scenario = electric_scenario()
    config = scenario.drive.electric
    lift = scenario.lift
    target = share * config.stall_force()
    # The payload whose holding force at h_0 is share x F_stall (eq. 39
    # is affine in the load mass: a secant step or two).
    for _ in range(3):
        force = abs(equilibrium_force_at_height(lift, 0.3))
        lift.inertia.load_mass += (target - force) / (
            abs(equilibrium_force_at_height(lift, 0.3)) / (
                lift.inertia.load_mass + lift.m_e - lift.inertia.load_mass))
    assert abs(equilibrium_force_at_height(lift, 0.3)) == pytest.approx(
        target, rel=1e-9)
    times, data = run(scenario, 50.0, 0.3, 1.0)
    current = data["drive"][column("current")]
    omega = data["drive"][column("motor_speed")]
    rise = data["lift"][2][-1] - 0.3
    if rises:
        assert rise > 1e-3
    else:
        late = times > 0.2
        np.testing.assert_allclose(current[late], config.max_current,
                                   rtol=1e-9)
        assert np.abs(omega[late]).max() < 0.01 * 50.0


def test_back_driven_with_the_brake_released_and_the_motor_off():
    """Current 0, brake released: the lift's weight turns the screw, which
    passes eta_b of it to the motor, whose drag b balances it: omega =
    -eta_b F r / b (quasi-static, F the holding force at each instant:
    within 1 % the lift's inertia and the screw's compliance)."""
    scenario = electric_scenario(command="current", brake="released",
                                 viscous_drag=0.2)
    config = scenario.drive.electric
    lift = scenario.lift
    times, data = run(scenario, 0.0, 0.6, 1.5)
    omega = data["drive"][column("motor_speed")]
    heights = data["lift"][2]
    late = times > 1.0
    expected = np.array([
        -config.back_efficiency * abs(equilibrium_force_at_height(lift, h))
        * config.screw_ratio / config.viscous_drag for h in heights[late]])
    np.testing.assert_allclose(omega[late], expected, rtol=0.01)
    assert heights[-1] < 0.6 - 0.01                     # it descends


def test_the_brake_holds():
    """Motor off, brake engaged: the lift stays put (its regularized
    friction creeps by the torque's share of its 60 N m: below 1e-6 m in
    2 s)."""
    scenario = electric_scenario(command="current", brake="engaged")
    times, data = run(scenario, 0.0, 0.6, 2.0)
    assert np.abs(data["lift"][2] - 0.6).max() < 1e-6


def test_with_an_inductance_the_current_lags_its_command():
    """L > 0: a current step of 5 A rises as 5 (1 - exp(-t R / L)) (the
    winding's first-order lag, tau = L / R = 10 ms), the brake engaged so
    that the back-EMF stays near zero (the rotor turns only by the brake's
    compliance: a few mrad), to 1e-3 of the step."""
    scenario = electric_scenario(command="current", brake="engaged",
                                 inductance=0.01)
    config = scenario.drive.electric
    times, data = run(scenario, 5.0, 0.3, 0.1)
    current = data["drive"][column("current")]
    tau = config.inductance / config.resistance
    np.testing.assert_allclose(current, 5.0 * (1 - np.exp(-times / tau)),
                               atol=5e-3)
