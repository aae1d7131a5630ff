"""N scissor stages in the minimal model (``geometry.stages``): its
inertia, potential energy and statics against the bodies' geometry, its
loop against the closed form, runs of both controllers."""

import math

import numpy as np
import pytest

from lift_drake.design import (equilibrium_force_at_height, feedback_gains,
                               linearize_at)
from lift_drake.errors import UserError
from lift_drake.models.minimal import equivalent_inertia
from lift_drake.parameters import LiftParameters
from lift_drake.scenario import load_scenario

N = 3


@pytest.fixture(scope="module")
def lift():
    params = LiftParameters()
    params.geometry.stages = N
    params.physical.initial_height, params.physical.final_height = 0.9, 3.0
    return params.validate()


def _bodies(lift, theta):
    """(mass, centre (x, z), d centre / d theta, spin / theta') of every
    body of both pantographs, from the geometry of the N-stage issue."""
    L, c, s, i = lift.L, math.cos(theta), math.sin(theta), lift.inertia
    bodies = []
    for _ in range(2):                                   # front and rear
        for k in range(1, N + 1):
            for spin in (1.0, -1.0):                     # bars a_k, b_k
                bodies.append((i.bar_mass, (L * c / 2, (k - 0.5) * L * s),
                               (-L * s / 2, (k - 0.5) * L * c), spin))
        bodies.append((i.roller_mass, (L * c, 0.0), (-L * s, 0.0), 0.0))
        bodies.append((i.roller_mass, (L * c, N * L * s),
                       (-L * s, N * L * c), 0.0))
    bodies.append((i.platform_mass + i.load_mass, (L / 2, N * L * s),
                   (0.0, N * L * c), 0.0))
    return bodies


def _energies(lift, theta, theta_dot):
    kinetic = potential = 0.0
    for mass, (x, z), (dx, dz), spin in _bodies(lift, theta):
        kinetic += 0.5 * mass * (dx**2 + dz**2) * theta_dot**2
        kinetic += 0.5 * lift.bar_Izz * (spin * theta_dot)**2
        potential += mass * lift.g * z
    return kinetic, potential


@pytest.mark.parametrize("theta", [0.2, 0.6, 1.1])
def test_inertia_and_potential_from_the_bodies(lift, theta):
    """Eq. (48)'s I_e and eq. (34)'s U for N stages against the sum over
    the 4N bars, 4 rollers and the platform (round-off: 1e-12)."""
    kinetic, potential = _energies(lift, theta, 0.7)
    inertia = equivalent_inertia(lift, math.cos(theta), math.sin(theta))
    assert 0.5 * inertia * 0.7**2 == pytest.approx(kinetic, rel=1e-12)
    assert lift.m_e * lift.g * lift.L * math.sin(theta) == pytest.approx(
        potential, rel=1e-12)
    # m_v is half of dI_e/dtheta / (L^2 sin 2 theta): a central difference
    # of the bodies' inertia (step 1e-6: error ~1e-10 relative).
    d = 1e-6
    slope = (2 * _energies(lift, theta + d, 1.0)[0]
             - 2 * _energies(lift, theta - d, 1.0)[0]) / (2 * d)
    assert 2 * lift.m_v * lift.L**2 * math.sin(2 * theta) == pytest.approx(
        slope, rel=1e-7)


@pytest.mark.parametrize("height", [0.9, 1.8, 3.0])
def test_statics_by_virtual_work(lift, height):
    """Eq. (39) for N stages, F = dU/ds, against a central difference of
    the bodies' potential energy along the roller coordinate."""
    theta, d = lift.theta_of_height(height), 1e-6
    dU = (_energies(lift, theta + d, 0.0)[1]
          - _energies(lift, theta - d, 0.0)[1]) / (2 * d)
    ds = -lift.L * math.sin(theta)
    assert equilibrium_force_at_height(lift, height) == pytest.approx(
        dU / ds, rel=1e-7)
    assert lift.height_of(theta) == pytest.approx(height, rel=1e-15)


def test_loop_poles_through_linearize(lift):
    """Drake's Linearize of the N-stage closed loop (the paper's
    controller) gives the closed form of eqs. 69-71 with I_e, m_e for N
    stages."""
    from lift_drake.analysis import analyze_loop

    scenario = load_scenario("A1_3stages")
    loop = analyze_loop(scenario)
    expected = linearize_at(lift, lift.theta_e, *feedback_gains(lift))
    np.testing.assert_allclose(loop.poles, expected.poles, rtol=1e-9)
    assert loop.stable


@pytest.mark.parametrize("controller", ["feedforward_feedback", "tracking"])
def test_three_stage_runs(controller):
    from lift_drake.simulation import simulate

    scenario = load_scenario("A1_3stages").replace(controller=controller,
                                                   duration=6.0)
    run = simulate(scenario)
    assert abs(run["h"][-1] - 3.0) < 1e-6
    assert abs(run["h"][0] - 0.9) < 1e-12
    if controller == "tracking":
        error = run["s"] - run["reference_position"]
        assert np.sqrt(np.mean(error**2)) < 1e-4


def test_a_model_of_fewer_stages_refuses_more(monkeypatch):
    # Every shipped model builds any N; a model declaring a limit
    # (``LiftModel.max_stages``) refuses more stages in one line.
    from lift_drake.models.plant import PlantLiftModel

    monkeypatch.setattr(PlantLiftModel, "max_stages", 1)
    with pytest.raises(UserError, match="lift.geometry.stages = 3 is "
                       "invalid for model 'plant', which builds at most 1 "
                       "stage.*use "):
        load_scenario("A1_3stages").replace(model="plant").validate()
    with pytest.raises(UserError, match="geometry.stages = 0 is invalid"):
        bad = LiftParameters()
        bad.geometry.stages = 0
        bad.validate()


@pytest.mark.parametrize("stages", [2, 3])
def test_energy_is_conserved_unforced_and_undamped(stages):
    """With F = 0 and no damping (Table 5's sigma = 0) the N-stage lift
    falls from h_e converting U into T: T + U stays constant (eq. 53),
    to the integrator's relative accuracy 1e-10 on the energy scale."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import (LogVectorOutput,
                                            SymbolicVectorSystem)

    from lift_drake.models.minimal import minimal_model_expressions
    from lift_drake.sizing import with_stages

    lift = with_stages(LiftParameters(), stages)
    lift.physical.viscous_damping = 0.0
    terms = minimal_model_expressions(lift)
    acc = terms.acceleration.Substitute(terms.control_force, 0.0)
    system = SymbolicVectorSystem(
        state=[terms.theta, terms.theta_dot],
        dynamics=[terms.theta_dot, acc],
        output=[terms.kinetic_energy + terms.potential_energy])
    builder = DiagramBuilder()
    builder.AddSystem(system)
    log = LogVectorOutput(system.get_output_port(), builder, 1e-3)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    context.SetContinuousState([lift.theta_e, 0.0])
    simulator = Simulator(diagram, context)
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    simulator.AdvanceTo(0.4)
    energy = log.FindLog(context).data()[0]
    theta = context.get_continuous_state_vector().GetAtIndex(0)
    assert theta < lift.theta_e - 0.3               # it really fell
    speed = context.get_continuous_state_vector().GetAtIndex(1)
    kinetic = 0.5 * equivalent_inertia(lift, math.cos(theta),
                                       math.sin(theta)) * speed**2
    # U became T: what the platform and bars lost in height they gained
    # in speed (U = m_e g L sin(theta) for N stages).
    drop = lift.m_e * lift.g * lift.L * (math.sin(lift.theta_e)
                                         - math.sin(theta))
    assert kinetic == pytest.approx(drop, rel=1e-8)
    assert np.max(np.abs(energy - energy[0])) < 1e-9 * abs(energy[0])
