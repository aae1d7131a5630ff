"""N scissor stages and the cylinder in the 3D models: the mechanism
(``mechanism.lift_mechanism``), the SDF plant (SAP and continuous) and the
redundant model, for N = 2 and 3 with each actuator, against the minimal
model of the same lift."""

import math

import numpy as np
import pytest

from lift_drake.design import equilibrium_force_at_height
from lift_drake.loads import GROUND, static_loads
from lift_drake.mechanism import lift_mechanism
from lift_drake.models import MODELS, make_model
from lift_drake.models.plant import PlantLiftModel
from lift_drake.models.redundant import (RedundantFormulation,
                                         mechanism_positions)
from lift_drake.scenario import load_scenario
from lift_drake.sizing import with_stages

MODELS_3D = ("plant", "continuous_plant", "redundant")
LIFTS = [(2, "roller"), (2, "cylinder"), (3, "roller"), (3, "cylinder")]


def scenario_of(stages, actuator):
    """N3_roller / N3_cylinder (scenarios/), with ``stages`` stages over
    the same bar angles (0.3 N -> 1.0 N m) and gains designed for it."""
    base = load_scenario(f"N3_{actuator}")
    return base.replace(lift=with_stages(base.lift, stages))


@pytest.mark.parametrize("stages, actuator", LIFTS)
def test_mechanism_closes_and_counts(stages, actuator):
    """4 N bars + platform + 4 rollers; per pantograph Table 6's 7 joints
    plus 3 per stage above the first (E_k, C_k, F_k); posed with every
    joint closed (the 5 N_b + 5 n_j constraints to round-off); as many
    degrees of freedom as the lift has: one."""
    lift = scenario_of(stages, actuator).lift
    mechanism = lift_mechanism(lift, 0.5 * stages)
    assert len(mechanism.bodies) == 4 * stages + 5
    assert len(mechanism.joints) == 2 * (7 + 3 * (stages - 1))
    f = RedundantFormulation(mechanism)
    q = mechanism_positions(mechanism)
    assert np.abs(f.constraints(q)).max() < 1e-14
    assert f.n_q - f.analyse(q).rank == 1


@pytest.mark.parametrize("model", ("minimal",) + MODELS_3D)
@pytest.mark.parametrize("stages, actuator", LIFTS)
def test_rest_state_and_statics(model, stages, actuator):
    """Posed at rest at a height, every loop closed to the model's rest
    tolerance, the outputs read the height and the actuator's coordinate,
    and the holding force of eq. (39) (generalized: ``design``) leaves every
    coordinate at rest: accelerations are round-off (measured <= 4e-11,
    bound 1e-8 m/s^2 or rad/s^2, against g = 9.8), while 1 % less force
    accelerates the lift by far more than that."""
    scenario = scenario_of(stages, actuator).replace(model=model)
    lift = scenario.lift
    system = make_model(scenario)
    context = system.CreateDefaultContext()
    height = 0.55 * stages
    system.SetRestState(context, height)
    assert system.residual_at_rest(context) <= system.rest_tolerance
    state = system.GetOutputPort("lift_state").Eval(context)
    assert state[2] == pytest.approx(height, abs=1e-12)
    theta = lift.theta_of_height(height)
    np.testing.assert_allclose(
        system.GetOutputPort("actuator_state").Eval(context),
        [lift.actuator_position(theta), 0.0], rtol=0, atol=1e-12)
    force = equilibrium_force_at_height(lift, height)
    port = system.get_input_port()
    port.FixValue(context, [force])
    assert np.abs(system.RestAccelerations(context)).max() < 1e-8
    system.SetRestState(context, height)
    port.FixValue(context, [0.99 * force])
    assert np.abs(system.RestAccelerations(context)).max() > 1e-3


@pytest.fixture(scope="module", params=LIFTS, ids=lambda p: f"{p[0]}-{p[1]}")
def runs(request):
    """3 s of the scenario's own controller (the paper's PD, its gains
    designed for the lift) on the minimal model and every 3D model: the
    force peak and the whole 2.5 s motion."""
    from lift_drake.simulation import simulate

    scenario = scenario_of(*request.param).replace(duration=3.0)
    return request.param[0], {
        model: simulate(scenario.replace(model=model))
        for model in ("minimal",) + MODELS_3D}


def test_models_agree_with_the_minimal_one(runs):
    """The exactly closed models integrate the same dynamics at Table 7's
    accuracy 1e-8: within 1e-5 m of the minimal model (measured
    5.3e-7 m for N = 3). The SAP plant's first-order steps and compliant
    closures put it 3.6e-3 m off for N = 1 at 1 ms (its
    agreement_tolerance 5e-3 m); the error in the bar angle is that of one
    stage, and the height N L sin(theta) multiplies it by N (measured
    1.0e-2 m and 1.1e-2 m for N = 3): within N x 5e-3 m."""
    stages, by_model = runs
    reference = by_model["minimal"]
    for model in MODELS_3D:
        run = by_model[model]
        assert np.array_equal(run.time, reference.time)
        error = np.abs(run["h"] - reference["h"]).max()
        bound = (stages * PlantLiftModel.agreement_tolerance
                 if model == "plant" else 1e-5)
        assert error < bound, (model, error)
        # It really moved: from h_0 to within 1 % of h_e.
        assert run["h"][-1] == pytest.approx(stages * 1.0, rel=1e-2)


def test_closures_hold_along_the_run(runs):
    """The continuous plant keeps every closure to 1e-9 m (its projection
    threshold 1e-10 m plus a step's drift); SAP's compliance opens them by
    at most 1e-3 m at 1 ms (N = 1: 2.8e-5 m at the force peak; N = 3's PD
    force is 18 times larger)."""
    _, by_model = runs
    stats = by_model["continuous_plant"].statistics
    assert stats["max_closure_residual"] <= 1e-9
    assert by_model["plant"].constraint_violation.max() < 1e-3


def test_cylinder_force_is_shared_and_pushes_along_its_line():
    """The cylinder's static load on each first-stage bar a_1: half the
    eq. (39) force along P - G, and the ground takes the weight of the
    whole lift and the cylinders' reaction (statics of the redundant model
    to 1e-9 relative)."""
    lift = load_scenario("N3_cylinder").lift
    loads = static_loads(lift, 1.5)
    assert loads.residual < 1e-12
    mechanism = lift_mechanism(lift, 1.5)
    theta = lift.theta_of_height(1.5)
    (x_G, z_G), d = lift.actuator.base_pin, lift.actuator.bar_pin_distance
    line = np.array([d * math.cos(theta) - x_G, d * math.sin(theta) - z_G])
    line /= np.linalg.norm(line)
    assert [f.body for f in loads.actuator_forces] == ["front_left_bar",
                                                       "rear_left_bar"]
    for f in loads.actuator_forces:
        np.testing.assert_allclose(
            f.force[[0, 2]], 0.5 * loads.actuator_force * line, rtol=1e-12)
    weight = sum(b.total_mass for b in mechanism.bodies) * lift.g
    on_ground = sum(f.force for f in loads.forces if f.body == GROUND)
    cylinders = sum(f.force for f in loads.actuator_forces)
    # The joints' forces on the ground and the cylinders' reactions on it
    # carry the weight: Newton for the whole lift.
    np.testing.assert_allclose(on_ground - cylinders, [0, 0, -weight],
                               rtol=0, atol=1e-9 * weight)


def test_every_model_builds_any_lift():
    assert set(MODELS.names(where=lambda m: m.max_stages is None)) == set(
        MODELS.names())
    assert set(MODELS.names(
        where=lambda m: "cylinder" in m.actuator_types)) == set(
        MODELS.names())


def test_redundant_model_chooses_a_new_partition_when_it_degenerates(
        monkeypatch):
    """The rows and coordinates partitioned at h_0 can lose rank along a
    run (four stages under the paper's PD, peak force 1.1e7 N: C_d's
    smallest singular value 4e-8 after 0.1 s on one machine; whether it
    happens depends on the round-off of the path, so it is not the test).
    Here every projection finds the partition "degenerate" (the condition
    threshold below any 1-norm condition number, which is >= 1): the model
    chooses a new one at every step and still follows the minimal model
    to within 1e-5 m (the 3D models' agreement bound above), since any
    full-rank partition gives the same motion."""
    from lift_drake.models import redundant
    from lift_drake.simulation import simulate

    monkeypatch.setattr(redundant, "MAX_CONDITION", 0.5)
    scenario = scenario_of(4, "roller").replace(duration=0.2)
    run = simulate(scenario.replace(model="redundant"))
    minimal = simulate(scenario.replace(model="minimal"))
    assert run.statistics["repartitions"] >= 10
    assert np.abs(run["h"] - minimal["h"]).max() < 1e-5


@pytest.mark.parametrize("actuator, pin", [("roller", None),
                                           ("cylinder", None),
                                           ("cylinder", 0.9)])
def test_every_body_of_three_stages_balances(actuator, pin):
    """Newton-Euler at rest for each of the 17 bodies of N3_roller and
    N3_cylinder (and its cylinder pinned 0.9 m from O, off the bar's
    centre, G = (1.2, 0)): the joints' forces and moments about the
    centroid, the weight and the actuators' (the cylinder's at P on bar
    a_1, its moment included) sum to zero within 1e-9 of the largest joint
    force (the statics residual is round-off, 1e-15 relative)."""
    lift = load_scenario(f"N3_{actuator}").lift
    if pin is not None:
        lift.actuator.bar_pin_distance, lift.actuator.base_pin = pin, [1.2,
                                                                     0.0]
        lift.actuator.closed_length, lift.actuator.open_length = 0.2, 1.2
        lift.validate()
    loads = static_loads(lift, 1.5)
    mechanism = lift_mechanism(lift, 1.5)
    scale = max(np.linalg.norm(f.force) for f in loads.forces)
    g = np.array([0.0, 0.0, -lift.g])
    for body in mechanism.bodies:
        on_body = [f for f in loads.forces + loads.actuator_forces
                   if f.body == body.name]
        force = sum(f.force for f in on_body) + body.total_mass * g
        moment = sum(f.moment for f in on_body)
        assert np.abs(force).max() < 1e-9 * scale, body.name
        assert np.abs(moment).max() < 1e-9 * scale * lift.L, body.name
