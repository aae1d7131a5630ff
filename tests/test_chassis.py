"""The lift on its chassis in the SAP plant (``lift_drake.chassis``):
the floating base's kinematics, the wheel reactions at rest against the
static analysis, and tipping beyond the static limit."""

import math

import numpy as np
import pytest

from lift_drake.chassis import ChassisOutputs
from lift_drake.errors import Tipped, UserError
from lift_drake.mechanism import lift_mechanism
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate
from lift_drake.stability import (ground_rotation, horizontal_loads,
                                  machine_loads, wheel_reactions)


def on_wheels(height=None, **stability):
    """Case B1's lift on the SAP plant standing on the default chassis; at
    rest at ``height`` (the controller's start and target) when given."""
    scenario = load_scenario("B1")
    scenario.model = "plant"
    scenario.stability.on_wheels = True
    scenario.stability.wind.speed = 0.0
    scenario.stability.manual_force = 0.0
    for name, value in stability.items():
        target = scenario.stability
        *path, last = name.split("__")
        for part in path:
            target = getattr(target, part)
        setattr(target, last, value)
    if height is not None:
        physical = scenario.lift.physical
        physical.initial_height = physical.final_height = height
    return scenario.validate()


def test_the_floating_chassis_kinematics_equal_drakes():
    """The batched kinematics (``TreeKinematics``) with the chassis's
    quaternion floating joint: every body's pose and velocity at a random
    state equal the plant's own to round-off (1e-12)."""
    from lift_drake.models.plant import PlantLiftModel

    scenario = on_wheels()
    model = PlantLiftModel.from_scenario(scenario)
    plant = model.lift.plant
    context = plant.CreateDefaultContext()
    x = np.random.default_rng(3).normal(
        size=plant.num_multibody_states()) * 0.3
    plant.SetPositionsAndVelocities(context, x)
    R, p, w, v = model.lift.kinematics.calc(plant.GetPositionsAndVelocities(
        context)[None])
    for index in plant.GetBodyIndices(plant.GetModelInstanceByName(
            "scissor_lift")):
        body = plant.get_body(index)
        pose = plant.EvalBodyPoseInWorld(context, body)
        velocity = plant.EvalBodySpatialVelocityInWorld(context, body)
        k = int(index)
        assert np.abs(R[0, k] - pose.rotation().matrix()).max() < 1e-12
        assert np.abs(p[0, k] - pose.translation()).max() < 1e-12
        assert np.abs(w[0, k] - velocity.rotational()).max() < 1e-12
        assert np.abs(v[0, k] - velocity.translational()).max() < 1e-12
    # The outputs of the one state through Drake's kinematics (what the
    # ports compute) are the batch's, to that round-off.
    batch = model.lift.outputs_from_states(x[None])
    one = model.lift.outputs_of_state(x)
    assert one.keys() == batch.keys()
    for name, values in batch.items():
        np.testing.assert_allclose(one[name], values, rtol=1e-10, atol=1e-12,
                                   err_msg=name)


def static_reactions(scenario, height):
    """``stability.wheel_reactions`` for the loads the dynamic run carries:
    the bodies' weights, the load at its placement (the overload factor
    is the static analysis's, not the run's), the wind and manual force
    toward ``wind_direction``."""
    config, lift = scenario.stability, scenario.lift
    loads = machine_loads(scenario, height)
    deck = np.array([0.0, 0.0, config.chassis.deck_height])
    R = ground_rotation(config)
    forces = [*loads.dead,
              (loads.payload_point[0] + [lift.load.offset_x,
                                         lift.load.offset_y, 0.0],
               lift.inertia.load_mass * loads.unit_weight)]
    forces += [(point + deck, R.T @ force) for point, force in
               horizontal_loads(config, lift, height,
                                math.radians(config.wind_direction))]
    chassis = config.chassis
    return wheel_reactions(np.asarray(chassis.wheels, float),
                           chassis.tyre_stiffness, forces)


def deviation_at_rest(scenario):
    """The largest |N_plant - N_static| over the last 0.2 s of a run held
    at rest, relative to the mean reaction; and the chassis's turn on its
    tyres, (N_max - N_min) / (k track), which the static analysis
    neglects."""
    result = simulate(scenario)
    height = result.signal("lift_state")[-1, 2]
    static = static_reactions(scenario, height)
    settled = result.signal("wheel_reactions")[result.time >= 0.8]
    deviation = np.abs(settled - static).max() / static.mean()
    chassis = scenario.stability.chassis
    track = np.ptp(np.asarray(chassis.wheels)[:, 1])
    turn = np.ptp(static) / (chassis.tyre_stiffness * track)
    return deviation, turn, height


@pytest.mark.parametrize("case", [
    {}, {"slope_lateral": 10.0},
    {"wind__speed": 12.5, "manual_force": 400.0, "wind_direction": 90.0}],
    ids=["level", "slope_10deg", "wind_and_manual_force"])
def test_at_rest_the_wheel_reactions_are_the_static_ones(case):
    """Held at rest at 0.8 m for 1 s, the SAP plant's wheel reactions equal
    the static analysis's within what the contact's compliance moves: the
    static analysis takes the chassis undeflected, while on its tyres it
    turns by about (N_max - N_min) / (k track), so the machine's centre of
    gravity (z_cog < 1.2 m here) moves sideways by z_cog times that and a
    wheel's reaction by that over the half track, relative to the mean:
    the tolerance is z_cog turn / (track / 2) with z_cog = 1.2 m, plus 5e-4
    for SAP's remaining oscillation about rest (measured 7e-5 level). A
    tenfold stiffer tyre shrinks the deviation at least fivefold (it is
    first order in 1/k; measured tenfold), which shows it is the
    compliance's."""
    soft = on_wheels(0.8, **case)
    soft.duration = 1.0
    deviation, turn, height = deviation_at_rest(soft)
    # The controller's feedforward is the level ground's equilibrium
    # force: on the slope its PD holds the difference with a steady error
    # (0.17 mm at 10 deg).
    assert height == pytest.approx(0.8, abs=1e-3)
    track = np.ptp(np.asarray(soft.stability.chassis.wheels)[:, 1])
    assert deviation <= 1.2 * turn / (track / 2) + 5e-4
    stiff = on_wheels(0.8, chassis__tyre_stiffness=5e6, **case)
    stiff.duration = 1.0
    stiff_deviation, _, _ = deviation_at_rest(stiff)
    if turn > 1e-3:
        assert stiff_deviation <= deviation / 5
    else:
        assert stiff_deviation <= 5e-4


def lateral_limit(scenario, height) -> float:
    """The lateral slope (deg) at which a rigid machine with its load at
    the platform's centre tips at ``height``: atan((track / 2) / z_cog),
    z_cog from the bodies' masses and poses (the chassis symmetric about
    the machine's centre line)."""
    lift, chassis = scenario.lift, scenario.stability.chassis
    bodies = lift_mechanism(lift, height).bodies
    masses = [(b.mass, b.position[2] + chassis.deck_height) for b in bodies]
    platform = next(b for b in bodies if b.name == "platform")
    masses.append((lift.inertia.load_mass,
                   platform.position[2] + chassis.deck_height))
    masses.append((chassis.mass, chassis.center_of_mass[2]))
    z_cog = sum(m * z for m, z in masses) / sum(m for m, _ in masses)
    track = np.ptp(np.asarray(chassis.wheels)[:, 1])
    return math.degrees(math.atan(track / 2 / z_cog))


def raising(slope: float):
    """B1's lift raised 0.3 -> 1.0 m by the tracking controller's S-curve
    (0.5 m/s, 3 s) across a lateral slope."""
    scenario = on_wheels(slope_lateral=slope)
    scenario.controller = "tracking"
    scenario.duration = 3.0
    return scenario.validate()


def test_beyond_the_static_limit_it_tips_inside_it_stands():
    """The static limit at the top (27.4 deg here) and at the start (42
    deg) computed independently of the plant. 3 deg beyond the top's, the
    raise stops as ``tipped`` before the top, with the chassis turned past
    the slope; 5 deg inside it the machine stands the whole run with every
    wheel on the ground. The margins cover the tyres' compliance, which
    adds about 0.7 deg of tilt at these slopes, and the raise's
    inertia."""
    top = lateral_limit(raising(0.0), 1.0)
    assert lateral_limit(raising(0.0), 0.3) > top + 10
    with pytest.raises(Tipped, match="tipped over") as tipped:
        simulate(raising(top + 3))
    partial = tipped.value.partial
    assert partial.signal("lift_state")[-1, 2] < 1.0
    assert math.degrees(partial.signal("chassis_tilt")[-1, 0]) > top + 3
    assert partial.signal("tip_margin")[-1, 0] < 0
    stood = simulate(raising(top - 5))
    assert stood.signal("lift_state")[-1, 2] == pytest.approx(1.0, abs=1e-3)
    assert stood.signal("tip_margin").min() > 0
    assert stood.signal("wheel_reactions").min() > 0


def test_the_tip_margin_is_the_distance_to_the_nearest_tipping_line():
    """Level ground, the default chassis (wheels at y = -0.1 and 1.1 m, x =
    -0.2 and 1.4 m) and the symmetric lift: the centre of gravity lies at
    y = 0.5 m, so the nearest tipping lines are the sides, 0.6 m away,
    less what the tyres' deflection turns (none: level and symmetric)."""
    scenario = on_wheels(0.8)
    scenario.duration = 0.1
    result = simulate(scenario)
    assert result.signal("tip_margin")[0, 0] == pytest.approx(0.6, abs=1e-6)
    assert result.signal("chassis_tilt").max() < 1e-3


def test_a_welded_model_refuses_to_stand_on_wheels():
    scenario = load_scenario("B1")
    scenario.model = "minimal"
    scenario.stability.on_wheels = True
    with pytest.raises(UserError, match="stability.on_wheels = true is "
                       "invalid for model 'minimal'.*use plant"):
        scenario.validate()


def test_chassis_outputs_name_one_reaction_per_wheel():
    from lift_drake.models.plant import PlantLiftModel

    scenario = on_wheels(chassis__wheels=[[0.0, 0.0], [1.2, 0.0],
                                          [0.6, 1.0]])
    model = PlantLiftModel.from_scenario(scenario)
    assert isinstance(model.lift.chassis, ChassisOutputs)
    assert model.extra_outputs["wheel_reactions"] == (
        "wheel_1", "wheel_2", "wheel_3")


def test_a_run_that_tips_exits_3_naming_it(tmp_path):
    """``lift-drake run`` of a raise 3 deg beyond the static limit: exit
    status 3, one line saying it tipped and when, the histories up to
    there kept as the partial CSV."""
    import subprocess
    import sys

    from pydrake.common.yaml import yaml_dump_typed

    scenario = raising(lateral_limit(raising(0.0), 1.0) + 3)
    path = tmp_path / "tip.yaml"
    path.write_text(yaml_dump_typed(scenario))
    done = subprocess.run(
        [sys.executable, "-m", "lift_drake", "run", str(path), "--out",
         str(tmp_path / "out")], capture_output=True, text=True)
    assert done.returncode == 3, done.stderr
    [line] = [line for line in done.stderr.splitlines()
              if "tipped over" in line]
    assert "t = " in line and "chassis tilt" in line
    assert (tmp_path / "out" / "B1_plant.partial.csv").is_file()


def wheel_geometry(diagram, result):
    """(contact points (N, wheels, 3), centre of gravity (N, 3)) of the
    run's logged positions (``ChassisOutputs``'s geometry)."""
    lift = diagram.model.lift
    chassis = lift.chassis
    q = result.signal("plant_positions")
    R, p, _, _ = lift.kinematics.calc(np.hstack(
        [q, np.zeros((len(q), lift.plant.num_velocities()))]))
    g = int(lift._ground.index())
    centres = p[:, g][:, None] + np.einsum("nij,wj->nwi", R[:, g],
                                           chassis.wheels)
    cog = np.einsum("b,nbi->ni", chassis.masses, p + np.einsum(
        "nbij,bj->nbi", R, chassis.coms)) / chassis.masses.sum()
    return centres - chassis.r * chassis.normal, cog


def test_the_wheel_reactions_are_the_contact_forces_in_a_transient():
    """B1_hydraulic on wheels (10 deg lateral slope, the design wind and
    manual force downhill), an emergency stop at full speed at 1.5 s: the
    valve closes, the platform stops and holds, and the wheels' load
    swings by more than 10 % of the weight. Along the ground's normal
    Newton's law of the whole machine holds at every sample: the recorded
    reactions (the tyre law at the state) sum to M a_n - M g_n - F_wind,n,
    a_n from the second difference of the centre of gravity's logged
    positions, which is SAP's own step (q_{n+1} = q_n + dt v_{n+1}, the
    forces taken at the step's end): to 1e-4 of the weight (measured
    1.5e-5: the quaternion's normalization and round-off)."""
    from lift_drake.diagram import build_diagram
    from lift_drake.drives import Fault

    scenario = load_scenario("B1_hydraulic")
    scenario.stability.on_wheels = True
    scenario.stability.slope_lateral = 10.0
    scenario.stability.wind_direction = 270.0
    scenario.duration = 2.0
    scenario.faults = [Fault(type="emergency_stop", time=1.5)]
    scenario.validate()
    diagram = build_diagram(scenario)
    result = simulate(scenario, lift_diagram=diagram)
    h = result["h"]
    # Held: within 1 mm, the oil column and the tyres ringing (0.12 mm).
    assert np.ptp(h[result.time >= 1.7]) < 1e-3
    assert h[-1] > 0.4
    lift = diagram.model.lift
    chassis = lift.chassis
    _, cog = wheel_geometry(diagram, result)
    mass = chassis.masses.sum()
    step = scenario.plant.time_step
    assert result.time[1] - result.time[0] == pytest.approx(step)
    inertia = mass * ((cog[2:] - 2 * cog[1:-1] + cog[:-2]) / step**2
                      @ chassis.normal)
    wind = sum(f for _, f in lift.horizontal_loads(scenario.start_height))
    weight = mass * scenario.lift.g
    external = (result.signal("wheel_reactions")[2:].sum(axis=1)
                - weight * chassis.normal[2] + wind @ chassis.normal)
    assert np.abs(inertia).max() > 0.1 * weight
    assert np.abs(inertia - external).max() < 1e-4 * weight


def held_on_features(*features, duration):
    """B1's lift held at 1.0 m on the default chassis on level ground, no
    wind, the ``features`` under its wheels."""
    from lift_drake.diagram import build_diagram

    scenario = on_wheels(1.0, ground_features=list(features))
    scenario.duration = duration
    scenario.validate()
    diagram = build_diagram(scenario)
    return scenario, diagram, simulate(scenario, lift_diagram=diagram)


def test_on_a_curb_the_machine_rests_on_three_wheels():
    """A 0.1 m curb under wheel 1, five times the tyres' deflection: the
    rigid chassis rests on wheels 1, 3 and 4 (wheel 2 off the ground),
    turned 3.5 deg. Settled (its last second within 1e-3 of the weight:
    SAP's regularized friction still creeps, 2.8e-4 measured),
    the reactions sum to the weight to 1e-5 (level ground: the friction
    is horizontal; measured 3.4e-6, the creep's accelerations) and split as the three-point statics of the logged
    contact points and centre of gravity say within 1 % of the weight:
    the braked tyres' friction keeps tangential forces from the
    settling, whose moments between contacts at different heights (the
    curb's 0.1 m) move normal load (measured 0.4 %)."""
    from lift_drake.stability import GroundFeature

    scenario, diagram, result = held_on_features(
        GroundFeature(wheel=1, type="curb", height=0.1), duration=3.0)
    reactions = result.signal("wheel_reactions")
    last = result.time >= 2.0
    settled = reactions[last]
    contacts, cog = wheel_geometry(diagram, result)
    weight = diagram.model.lift.chassis.masses.sum() * scenario.lift.g
    assert np.ptp(settled, axis=0).max() < 1e-3 * weight
    assert (settled[:, 1] == 0).all() and (settled[:, [0, 2, 3]] > 0).all()
    assert np.abs(settled.sum(axis=1) - weight).max() < 1e-5 * weight
    k = np.flatnonzero(last)[-1]
    on = [0, 2, 3]
    A = np.vstack([np.ones(3), contacts[k, on, 0], contacts[k, on, 1]])
    statics = np.linalg.solve(A, weight * np.array([1, cog[k, 0],
                                                    cog[k, 1]]))
    assert np.abs(reactions[k, on] - statics).max() < 0.01 * weight
    assert 3.0 < math.degrees(result.signal("chassis_tilt")[k, 0]) < 4.0


def test_a_wheel_drops_into_a_pothole_and_lands_on_its_bottom():
    """The ground under wheel 1 gives way by 0.1 m at 0.5 s: until then the
    run is the level one (reactions within 1e-6 of the weight of it), the
    run reports the event, wheel 1 loses its load at once and lands on
    the hole's bottom, 0.1 m lower (its contact point 0.1 m below the
    others' plane, within the tyre's deflection, 3 cm), carrying load
    again; the machine rocks (6 deg here) and stands."""
    from lift_drake.stability import GroundFeature

    scenario, diagram, result = held_on_features(
        GroundFeature(wheel=1, type="pothole", depth=0.1, time=0.5),
        duration=2.0)
    assert result.events == ["t = 0.5 s: the ground under wheel_1 gave way"
                             " (a pothole 0.1 m deep)"]
    _, _, level = held_on_features(duration=0.5)
    reactions = result.signal("wheel_reactions")
    before = result.time <= 0.5
    weight = diagram.model.lift.chassis.masses.sum() * scenario.lift.g
    assert np.abs(reactions[before] - level.signal("wheel_reactions")
                  ).max() < 1e-6 * weight
    assert reactions[result.time >= 0.51][0, 0] == 0
    contacts, _ = wheel_geometry(diagram, result)
    landed = (result.time > 0.6) & (reactions[:, 0] > 0.05 * weight)
    assert landed.any()
    k = np.flatnonzero(landed)[0]
    drop = contacts[k, 1:, 2].mean() - contacts[k, 0, 2]
    assert drop == pytest.approx(0.1, abs=0.03)
    assert result.signal("tip_margin").min() > 0
    pad = diagram.model.lift.plant.GetJointByName("pothole_1")
    q = result.signal("plant_positions")[:, pad.position_start()]
    assert q[before].max() == 0 and q[-1] == pytest.approx(-0.1, abs=1e-3)


def test_ground_features_are_checked():
    from lift_drake.stability import GroundFeature

    scenario = on_wheels()
    scenario.stability.ground_features = [
        GroundFeature(wheel=2, type="curb"), GroundFeature(wheel=2)]
    with pytest.raises(UserError, match="one feature per wheel"):
        scenario.validate()
    scenario.stability.ground_features = [GroundFeature(type="hole")]
    with pytest.raises(UserError, match="type = 'hole' is invalid"):
        scenario.validate()
    scenario.stability.ground_features = [
        GroundFeature(type="pothole", depth=-0.1)]
    with pytest.raises(UserError, match="depth = -0.1 is invalid"):
        scenario.validate()
