"""The hydraulic drive against closed forms (``lift_drake.drives.
hydraulic``): the holding pressure, the hydraulic resonance through
Drake's Linearize, a flow-limited raise, the relief against an overload,
a hose burst with and without the load-holding valve, the lowering flow
control, and the energy balance of a raise."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import Linearize
from scipy.integrate import solve_ivp

from drive_helpers import harness, run as drive_run
from lift_drake.design import equilibrium_force_at_height
from lift_drake.drives import Fault
from lift_drake.drives.hydraulic import (OUTPUT_NAMES, operating_point,
                                         rod_geometry)
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate


def hydraulic_scenario(**changes):
    """The paper's lift (A1) on a single-acting 110 mm cylinder, no
    leakage (the closed forms have none)."""
    scenario = load_scenario("A1").replace(controller="valve_tracking",
                                           **changes)
    drive = scenario.drive
    drive.type = "hydraulic"
    drive.hydraulic.cylinder.bore = 0.11
    drive.hydraulic.cylinder.rod = 0.05
    drive.hydraulic.load_holding.seat_leakage = 0.0
    return scenario


def run(scenario, command, height, duration, accuracy=1e-10):
    """``drive_helpers.run`` at 1e-10 (the rest test checks 1e-9)."""
    return drive_run(scenario, command, height, duration, accuracy)


def column(name):
    return OUTPUT_NAMES.index(name)


def test_at_rest_the_chamber_holds_the_lift_with_its_pressure():
    """Valve centred, 1 s: chamber A's pressure stays the holding force
    over the bore's area (eq. 39 on the cylinder's axis) to 1e-9, and the
    platform stays where it is (no leakage: nothing moves)."""
    scenario = hydraulic_scenario()
    for height in (0.3, 0.65, 1.0):
        times, data = run(scenario, 0.0, height, 1.0)
        force = equilibrium_force_at_height(scenario.lift, height)
        pressure = -force / scenario.drive.hydraulic.cylinder.area_a
        np.testing.assert_allclose(data["drive"][column(
            "chamber_a_pressure")], pressure, rtol=1e-9)
        assert np.abs(data["lift"][2] - height).max() < 1e-9


@pytest.mark.parametrize("acting, holding", [("single", "check"),
                                             ("single", "none"),
                                             ("double", "counterbalance")])
def test_the_linearized_resonance_is_the_closed_form(acting, holding):
    """Drake's Linearize of the minimal model and the drive at rest, valve
    centred: the oscillatory pole pair's magnitude is omega_h,
    omega_h^2 = (beta (A_A^2 / V_A + A_B^2 / V_B) + k_q) / m_eq
    (``operating_point``: Merritt's oil springs, the lift's own stiffness
    at the rod k_q = k / (dx/dtheta)^2 from eq. 71 with k_c = 0, its
    inertia I_e / (dx/dtheta)^2 from eq. 48), to 1e-6: the linearization
    is exact (autodiff), the closed form independent of the systems.
    Without k_q the closed form is off by the lift's stiffness's share
    (3e-3 here)."""
    scenario = hydraulic_scenario()
    config = scenario.drive.hydraulic
    config.cylinder.acting = acting
    config.load_holding.type = holding
    config.cylinder.leakage = 0.0
    height = 0.65
    diagram, context, _ = harness(scenario, 0.0, height)
    # The energy states integrate powers (the pump runs over the relief
    # at rest): not an equilibrium of theirs, and nothing depends on them.
    linear = Linearize(diagram, context,
                       input_port_index=InputPortSelection.kNoInput,
                       output_port_index=OutputPortSelection.kNoOutput,
                       equilibrium_check_tolerance=math.inf)
    # The spool (the drive's first two states, after the model's two) is
    # its own pair at 35 Hz, decoupled with the valve closed: left out.
    A = np.delete(np.delete(linear.A(), [2, 3], axis=0), [2, 3], axis=1)
    poles = np.linalg.eigvals(A)
    pair = poles[np.argmax(np.abs(poles.imag))]
    point = operating_point(scenario, height)
    assert abs(pair.imag) > 0
    assert abs(pair) == pytest.approx(point.natural_frequency, rel=1e-6)
    assert abs(abs(pair) - math.sqrt(point.oil_stiffness / point.mass)) \
        > 1e-4 * abs(pair)


def test_a_fully_open_valve_raises_at_the_pumps_flow():
    """u = 1: the spool fully open, the relief shut (the load's pressure
    and the valve's drop stay below it): the pump's whole flow goes to the
    cylinder, so over the second second the rod's mean speed is Q_p / A_A
    less the flow that the line's and the chamber's oil takes or gives as
    their pressure changes, (V / beta) p' (1.5 % of Q_p here: the holding
    pressure falls as the lift rises, the hoses are compliant), within
    0.5 % (the resonance rings at 16 Hz, sampled every millisecond)."""
    from lift_drake.drives.hydraulic import PARAMETERS, \
        effective_bulk_modulus, parameter_values

    scenario = hydraulic_scenario()
    config = scenario.drive.hydraulic
    diagram, context, logs = harness(scenario, 1.0, 0.3, period=1e-3)
    simulator = Simulator(diagram, context)
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    simulator.AdvanceTo(2.0)
    times = logs["lift"].FindLog(context).sample_times()
    drive = logs["drive"].FindLog(context).data()
    speed = scenario.lift.actuator.extension_sign * \
        logs["actuator"].FindLog(context).data()[1]
    P = dict(zip(PARAMETERS, parameter_values(config, scenario)))
    sigma, x_0, q_0, _ = rod_geometry(config, scenario.lift, 0.3)
    x = x_0 + sigma * (logs["actuator"].FindLog(context).data()[0] - q_0)
    c = config.cylinder
    nodes = [(drive[column("line_pressure")], c.hose_volume_a + 0 * x,
              c.hose_volume_a),
             (drive[column("chamber_a_pressure")],
              c.dead_volume_a + c.area_a * x, 0.0)]
    compression = sum(
        volume / np.array([effective_bulk_modulus(float(pk), float(vk),
                                                  hose, P)
                           for pk, vk in zip(p, volume)])
        * np.gradient(p, times) for p, volume, hose in nodes)
    late = times > 1.0
    expected = (config.supply.pump_flow - compression[late].mean()) \
        / c.area_a
    assert speed[late].mean() == pytest.approx(expected, rel=5e-3)
    assert abs(compression[late].mean()) < 0.03 * config.supply.pump_flow
    assert drive[column("relief_flow")][late].max() == 0.0


def test_against_an_overload_the_relief_takes_the_pumps_flow():
    """A payload whose holding pressure exceeds the relief's full-flow
    pressure, valve open: the check valve stays shut, the lift does not
    rise, and the supply settles on the relief's curve where it passes
    the whole pump flow, p_s = p_full (closed form of the linear
    characteristic)."""
    scenario = hydraulic_scenario()
    scenario.lift.inertia.load_mass = 12000.0
    config = scenario.drive.hydraulic
    times, data = run(scenario, 1.0, 0.3, 1.0)
    force = equilibrium_force_at_height(scenario.lift, 0.3)
    assert -force / config.cylinder.area_a > config.supply.relief_full_flow
    np.testing.assert_allclose(data["drive"][column("supply_pressure")][-1],
                               config.supply.relief_full_flow, rtol=1e-6)
    np.testing.assert_allclose(data["drive"][column("relief_flow")][-1],
                               config.supply.pump_flow, rtol=1e-6)
    assert data["lift"][2].max() - 0.3 < 1e-6


def test_the_quasistatic_supply_balances_the_flows():
    """The supply pressure of a pump without a volume is the root of the
    pump's flow less the relief's and the metering edge's
    (``_float_supply_root``): with the edge shut, the relief's full-flow
    pressure exactly (the linear characteristic's closed form); with it
    open, the root scipy's brentq finds to the same 1e-3 Pa."""
    from scipy.optimize import brentq

    from lift_drake.drives.hydraulic import (PARAMETERS, _float_supply_root,
                                             parameter_values)

    scenario = hydraulic_scenario()
    P = dict(zip(PARAMETERS, parameter_values(scenario.drive.hydraulic,
                                              scenario)))
    assert _float_supply_root(False, 9.9e6, 0.0, 0.0, 0.3, P) == P["p_full"]
    for p_line, opening in [(9.9e6, 0.03), (6.2e6, 0.27), (1e5, 1.0)]:
        def balance(p_s):
            dp = p_s - p_line
            relief = P["pump_flow"] * max(0.0, p_s - P["p_crack"]) / (
                P["p_full"] - P["p_crack"])
            return (P["pump_flow"] - relief - P["K_v"] * opening * dp
                    / (dp * dp + P["p_lam"] ** 2) ** 0.25)

        expected = brentq(balance, p_line - 1.0, P["p_full"] + 1e6,
                          xtol=1e-4)
        assert _float_supply_root(False, p_line, 0.0, opening, 0.0, P) \
            == pytest.approx(expected, abs=2e-3)


def _burst(holding: str):
    scenario = hydraulic_scenario(initial_height=1.0)
    scenario.faults = [Fault(type="hose_burst", time=0.5)]
    scenario.drive.hydraulic.load_holding.type = holding
    scenario.drive.hydraulic.burst.diameter = 0.0015
    return scenario


def test_a_hose_burst_with_the_load_holding_valve_holds():
    """The line bursts at full height, the check valve shuts the chamber
    off: the platform drops less than 1 mm in 5 s (the default seat's
    leakage)."""
    scenario = _burst("check")
    scenario.drive.hydraulic.load_holding.seat_leakage = 1e-15
    times, data = run(scenario, 0.0, 1.0, 5.5, accuracy=1e-8)
    assert data["drive"][column("line_pressure")][-1] < 1e5   # burst
    assert 1.0 - data["lift"][2].min() < 1e-3


def test_a_hose_burst_without_it_follows_the_orifice():
    """No load-holding valve: the chamber drains through the burst
    orifice, and the rod follows the quasi-static closed form A_A x' =
    -C_d A_o sqrt(2 p_A / rho), p_A = F(x) / A_A (eq. 39 along the
    travel), integrated by scipy apart from the drive. Within 2 %: the
    lift's inertia and the oil's compression, which the closed form
    leaves out, cost 0.2 % of the height lost here."""
    scenario = _burst("none")
    config = scenario.drive.hydraulic
    lift = scenario.lift
    times, data = run(scenario, 0.0, 1.0, 3.5, accuracy=1e-8)
    sigma, x_0, q_0, _ = rod_geometry(config, lift, 1.0)
    area = config.cylinder.area_a
    orifice = config.burst.discharge_coefficient * math.pi * \
        config.burst.diameter**2 / 4

    def height_of_rod(x):
        q = q_0 + (x - x_0) / sigma          # the roller's s
        return lift.top_height * math.sin(math.acos(q / lift.L))

    def rate(t, x):
        force = -equilibrium_force_at_height(lift, height_of_rod(x[0]))
        p_a = force / area
        return [-orifice * math.sqrt(2 * p_a / config.oil.density) / area]

    after = times >= 0.5
    closed = solve_ivp(rate, (0.5, times[-1]), [x_0], t_eval=times[after],
                       rtol=1e-10, atol=1e-12)
    expected = np.array([height_of_rod(x) for x in closed.y[0]])
    lost, expected_lost = 1.0 - data["lift"][2][after], 1.0 - expected
    assert expected_lost[-1] > 0.01                 # it does descend
    np.testing.assert_allclose(lost[-1], expected_lost[-1], rtol=0.02)


def test_lowering_speed_does_not_depend_on_the_payload():
    """Single-acting, lowering at full command through the pressure-
    compensated flow control, from 0.6 m: the rod's speed is Q_lower /
    A_A at 0 kg and at 2000 kg within 2 % of each other (the compensator
    holds its flow once the load's pressure is a few times its spring's
    5 bar)."""
    speeds = []
    for payload in (0.0, 2000.0):
        scenario = hydraulic_scenario()
        scenario.lift.inertia.load_mass = payload
        times, data = run(scenario, -1.0, 0.6, 1.5)
        sigma = scenario.lift.actuator.extension_sign
        speeds.append(sigma * data["actuator"][1][times > 1.0].mean())
    config = scenario.drive.hydraulic
    expected = -config.load_holding.lowering_flow / config.cylinder.area_a
    assert speeds[0] == pytest.approx(speeds[1], rel=0.02)
    for speed in speeds:
        assert speed == pytest.approx(expected, rel=0.02)


def test_the_energy_of_a_raise_balances():
    """The valve controller raises 2000 kg from 0.3 m toward 1.0 m for 8 s:
    the pump's work equals the lift's potential and kinetic energy gained, the
    guides' viscous loss (integrated from the recorded speeds) and the
    drive's own losses and stored energy (its integrated powers: valve,
    relief, load holding, seal friction, oil), to 1e-4 relative."""
    scenario = hydraulic_scenario(duration=8.0)
    scenario.tracking.limits.max_speed = 0.3
    scenario.tracking.limits.max_acceleration = 0.5
    scenario.tracking.limits.max_jerk = 2.0
    scenario.simulator.accuracy = 1e-9
    result = simulate(scenario.validate())
    lift = scenario.lift
    energy = result.signals["drive_state"]
    names = result.signal_columns["drive_state"]

    def total(name):
        return energy[-1, names.index(name)] - energy[0, names.index(name)]

    from lift_drake.design import equivalent_inertia

    theta, theta_dot = result["theta"], result["theta_dot"]
    m_e = lift.m_e
    potential = m_e * lift.g * lift.L * (np.sin(theta[-1])
                                         - np.sin(theta[0]))
    kinetic = 0.5 * equivalent_inertia(lift, theta[-1]) * theta_dot[-1]**2
    guides = np.trapezoid(lift.sigma_e * result["s_dot"]**2, result.time)
    spent = (potential + kinetic + guides + total("valve_loss")
             + total("relief_loss") + total("holding_loss")
             + total("friction_loss") + total("oil_energy"))
    assert total("pump_work") == pytest.approx(spent, rel=1e-4)
    assert result["h"][-1] - 0.3 > 0.5     # a raise (the pump's flow
    # limits its speed: 0.56 m in 8 s)


def every_structure(test):
    """``test`` for every structure of the circuit (acting and load
    holding, supply, a supply volume or not) and either bulk modulus (the
    mixture's or a constant)."""
    for mark in (pytest.mark.parametrize("beta_const", [0.0, 1.2e9]),
                 pytest.mark.parametrize("supply,volume", [
                     ("pump", False), ("pump", True), ("pressure", False)]),
                 pytest.mark.parametrize("acting,holding", [
                     ("single", "check"), ("single", "none"),
                     ("double", "counterbalance"), ("double", "none")])):
        test = mark(test)
    return test


def structure_case(acting, holding, supply, volume, beta_const):
    """(values, P, structure) of ``hydraulic_scenario``'s drive for the
    structure, its parameters as Python floats (as the drive reads them,
    ``_values``) in order and by name, a hose burst at 0.5 s."""
    from lift_drake.drives.hydraulic import PARAMETERS, parameter_values

    scenario = hydraulic_scenario()
    values = parameter_values(scenario.drive.hydraulic, scenario).tolist()
    values[PARAMETERS.index("beta_const")] = beta_const
    values[PARAMETERS.index("burst_time")] = 0.5
    values[PARAMETERS.index("volume_s")] = 1e-3 if volume else 0.0
    structure = {"acting": acting, "supply": supply,
                 "supply_volume": volume, "holding": holding,
                 "burst": True}
    return values, dict(zip(PARAMETERS, values)), structure


@every_structure
def test_the_laws_written_out_equal_the_laws_to_the_bit(
        acting, holding, supply, volume, beta_const):
    """The float path (``float_laws``, the laws and the quasi-static
    supply's arguments written out as Python; ``float_step``, a discrete
    drive's step) makes the laws' own operations in their order: equal
    results, to the last bit, at random states, commands and times for
    every structure (a hose burst included, before and after it)."""
    import random

    from lift_drake import rkc
    from lift_drake.drives.hydraulic import (
        STATE_NAMES, _float_supply_root, drive_outputs, float_laws,
        float_step, hydraulic_law, pressures)

    values, P, structure = structure_case(acting, holding, supply, volume,
                                          beta_const)
    law, outputs, supply_inputs = float_laws(structure, beta_const)
    step = float_step(structure, beta_const, (2, 3))
    quasistatic = supply == "pump" and not volume
    rng = random.Random(3)
    for _ in range(300):
        state = [rng.uniform(-1.2, 1.2), rng.uniform(-2, 2)] + [
            rng.uniform(-0.1, 2.5) for _ in range(4)] + [
            rng.uniform(0, 5) for _ in STATE_NAMES[6:]]
        u, q, q_dot = (rng.uniform(-1.5, 1.5), rng.uniform(-0.3, 0.3),
                       rng.uniform(-0.2, 0.2))
        t = rng.uniform(0, 1)
        p = pressures(structure, state, P)
        assert law(t, state, u, q, q_dot, p["s"], values) == \
            hydraulic_law(structure, t, state, u, q, q_dot, P, p)
        assert outputs(state, p["s"], values) == \
            drive_outputs(structure, state, P, p)
        if quasistatic:
            assert _float_supply_root(acting == "double", *supply_inputs(
                state, values), P) == p["s"]
        # Two steps of 3 stages over 0.1 ms (stable or not: the same
        # operations either way).
        x = state
        for k in range(2):
            x = rkc.step(lambda y, time: hydraulic_law(
                structure, time, y, u, q, q_dot, P,
                pressures(structure, y, P)), x, t + k * 1e-4, 1e-4, 3)
        assert step(t, state, u, q, q_dot, 1e-4, p["s"], values, P) == x


@every_structure
def test_the_laws_written_out_for_arrays_equal_the_float_ones(
        acting, holding, supply, volume, beta_const):
    """A recording's path (``array_laws``, the outputs, the rod's force
    and the quasi-static supply's arguments written out for numpy arrays;
    ``_array_supply_root``, the supply's root of every sample at once)
    gives, at 300 random states at once, each state's float results: the
    same operations, equal but for numpy's tanh and pow, which may differ
    from the C library's in the last bit (4e-16 relative each; 1e-13 of
    each output's largest, a flow being a difference of terms up to 100
    times larger, bounds the few roundings they go through)."""
    import random

    from lift_drake.drives.hydraulic import (
        OUTPUT_NAMES, STATE_NAMES, _array_supply_root, _float_supply_root,
        array_laws, float_laws, rod_force)

    values, P, structure = structure_case(acting, holding, supply, volume,
                                          beta_const)
    _, outputs, supply_inputs = float_laws(structure, beta_const)
    outputs_a, force_a, supply_inputs_a = array_laws(structure, beta_const)
    rng = random.Random(5)
    states = [[rng.uniform(-1.2, 1.2), rng.uniform(-2, 2)] + [
        rng.uniform(-0.1, 2.5) for _ in range(4)] + [
        rng.uniform(0, 5) for _ in STATE_NAMES[6:]] for _ in range(300)]
    q_dot = [rng.uniform(-0.2, 0.2) for _ in states]
    double = acting == "double"
    quasistatic = supply == "pump" and not volume
    p_s = [_float_supply_root(double, *supply_inputs(x, values), P)
           if quasistatic else 0.0 for x in states]
    x = np.array(states).T
    with np.errstate(all="ignore"):
        p_s_a = _array_supply_root(double, *supply_inputs_a(x, values), P) \
            if quasistatic else np.zeros(len(states))
        # The outputs from the float roots: the roots compared apart.
        got = np.column_stack([np.broadcast_to(c, (len(states),)) for c in
                               outputs_a(x, np.array(p_s), values)])
        force = np.broadcast_to(force_a(x, np.array(q_dot), values)[0],
                                (len(states),))
    expected = np.array([outputs(s, p, values) for s, p in zip(states, p_s)])
    for column, name in enumerate(OUTPUT_NAMES):
        np.testing.assert_allclose(
            got[:, column], expected[:, column], rtol=0, err_msg=name,
            atol=1e-13 * np.abs(expected[:, column]).max())
    expected_force = np.array([rod_force(structure, s, v, P)
                               for s, v in zip(states, q_dot)])
    np.testing.assert_allclose(force, expected_force, rtol=0,
                               atol=1e-13 * np.abs(expected_force).max())
    # The root iterates to 1e-3 Pa: a last-bit difference of a balance
    # moves it by far less than that.
    np.testing.assert_allclose(p_s_a, p_s, rtol=0, atol=1e-3)


def _pressure_modes(scenario, times) -> np.ndarray:
    """The eigenvalues of the pressures' Jacobian, the spool's two left
    out, at each of ``times`` of ``scenario``'s run (one row each)."""
    from lift_drake.diagram import build_diagram
    from lift_drake.drives.hydraulic import stiffness

    spool = np.array(stiffness(scenario)[1])
    built = build_diagram(scenario)
    context = built.create_context(scenario)
    simulator = Simulator(built.diagram, context)
    drive = built.drive
    rows = []
    for t in times:
        simulator.AdvanceTo(t)
        own = drive.GetMyContextFromRoot(context)
        law, x = drive._law_of(own), np.array(drive._states(own))
        # The nodes (spool, its rate, supply, line, chambers A and B):
        # forward differences of relative step 1e-7 (truncation and
        # rounding about 1e-7 relative of the entries).
        n = column("chamber_b_pressure") + 1
        f_0 = np.array(law(list(x), t))[:n]
        jacobian = np.empty((n, n))
        for i in range(n):
            dx = 1e-7 * max(1.0, abs(x[i]))
            shifted = x.copy()
            shifted[i] += dx
            jacobian[:, i] = (np.array(law(list(shifted), t))[:n]
                              - f_0) / dx
        eigenvalues = np.linalg.eigvals(jacobian)
        spools = np.isclose(eigenvalues[:, None], spool[None],
                            rtol=1e-4).any(axis=1)
        rows.append(eigenvalues[~spools])
    return np.array(rows)


@pytest.mark.parametrize("name", ["B1_hydraulic", "N3_hydraulic"])
def test_the_stiffness_bounds_the_modes_met_on_a_run(name):
    """``stiffness``' real rate is at least the largest eigenvalue of the
    pressures' Jacobian at every state of the scenario's SAP run (sampled
    every 0.1 s), which the discrete drive's schedule keeps stable; those
    eigenvalues are real (the pressures form an RC network)."""
    from lift_drake.drives.hydraulic import stiffness

    scenario = load_scenario(name).replace(model="plant")
    modes = _pressure_modes(scenario, np.arange(0.05, scenario.duration,
                                                0.1))
    assert np.all(np.abs(modes.imag) <= 1e-4 * np.abs(modes) + 1e-6)
    largest = np.max(np.abs(modes))
    real_rate = stiffness(scenario)[0]
    assert real_rate >= largest
    # and the run met modes close to the bound (B1 0.89 of it, N3 0.79):
    # it does not waste stages.
    assert largest >= 0.7 * real_rate


def test_the_stiffness_bounds_a_counterbalance_valves_pilot():
    """A double-acting cylinder lowered through a counterbalance valve
    (1.0 -> 0.4 m): at the states of its run where the valve's pilot
    ramps its opening (0 < (p_A + r p_B - setting) / range < 1, 3.7 % of
    the run), the pressures' modes stay real and within the bound
    (trace and the pilot's term: 2.1e4 1/s; met 3.6e3)."""
    from lift_drake.drives.hydraulic import stiffness

    scenario = load_scenario("B1_hydraulic").replace(model="plant")
    scenario.drive.hydraulic.cylinder.acting = "double"
    holding = scenario.drive.hydraulic.load_holding
    holding.type = "counterbalance"
    scenario.lift.physical.initial_height = 1.0
    scenario.lift.physical.final_height = 0.4
    scenario = scenario.validate()
    result = simulate(scenario)
    opening = (result["chamber_a_pressure"] + holding.pilot_ratio
               * result["chamber_b_pressure"] - holding.setting
               ) / holding.range
    ramp = result.time[(opening > 0) & (opening < 1)]
    assert len(ramp) > 100
    modes = _pressure_modes(scenario, ramp[::len(ramp) // 20])
    assert np.all(np.abs(modes.imag) <= 1e-4 * np.abs(modes) + 1e-6)
    assert stiffness(scenario)[0] >= np.max(np.abs(modes))


@pytest.mark.parametrize("acting", ["single", "double"])
def test_the_stiffness_bounds_a_lift_without_load_holding(acting):
    """No load-holding valve: the line and chamber A are one node, which
    the bound covers as it covers chamber B (before, it had neither: a
    bound of 0)."""
    from lift_drake.drives.hydraulic import node_rates, stiffness

    scenario = load_scenario("B1_hydraulic").replace(model="plant",
                                                     duration=5.0)
    scenario.drive.hydraulic.cylinder.acting = acting
    scenario.drive.hydraulic.load_holding.type = "none"
    scenario = scenario.validate()
    modes = _pressure_modes(scenario, np.arange(0.05, scenario.duration,
                                                0.25))
    assert np.all(np.abs(modes.imag) <= 1e-4 * np.abs(modes) + 1e-6)
    assert stiffness(scenario)[0] >= np.max(np.abs(modes))
    assert ("chamber_b" in node_rates(scenario)) == (acting == "double")


def test_a_drive_too_stiff_for_the_plants_step_is_refused():
    """A hose of 1e-9 m^3 relaxes at 3.3e8 1/s: beyond what 100
    evaluations a step hold at 1 ms (rkc.largest_rate: 2.9e6 1/s), refused
    in one line naming both; on a continuous model it runs."""
    from lift_drake.errors import UserError

    scenario = load_scenario("B1_hydraulic").replace(model="plant")
    scenario.drive.hydraulic.cylinder.hose_volume_a = 1e-9
    with pytest.raises(UserError, match=r"too stiff for plant.time_step = "
                       r"0.001 s: its volumes' modes \(up to 3.299e\+08 "
                       r"1/s\) .* need more than 100 evaluations a step "
                       r"\(which hold volumes' modes up to 2.939e\+06"):
        scenario.validate()
    scenario.replace(model="minimal").validate()
