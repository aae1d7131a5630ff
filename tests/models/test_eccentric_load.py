"""An eccentric load (``lift.load``): where each model puts it, and what a
model of ideal joints makes of it."""

import math
import re

import numpy as np
import pytest

from lift_drake.errors import UserError
from lift_drake.loads import static_loads
from lift_drake.mechanism import lift_mechanism
from lift_drake.parameters import LiftParameters
from lift_drake.scenario import load_scenario

OFFSET = (0.2, 0.3)     # m along X and Y from the platform's centre


def _eccentric(scenario):
    scenario.lift.load.offset_x, scenario.lift.load.offset_y = OFFSET
    return scenario.validate()


def test_the_minimal_model_refuses_an_eccentric_load():
    with pytest.raises(UserError, match="invalid for model 'minimal', which "
                       "is planar and symmetric"):
        _eccentric(load_scenario("A1"))


def test_an_offset_off_the_platform_is_refused():
    lift = LiftParameters()
    lift.load.offset_y = 0.6
    with pytest.raises(UserError, match="load.offset_y = 0.6 is invalid: "
                       "must lie on the platform, within \\+-0.5 m"):
        lift.validate()


def test_the_sdf_places_the_load_at_its_offset():
    from lift_drake.models import make_model

    scenario = _eccentric(load_scenario("B1"))
    model = make_model(scenario)
    plant = model.lift.plant
    context = plant.CreateDefaultContext()
    platform = plant.GetBodyByName("platform")
    load = plant.GetBodyByName("load")
    offset = (plant.EvalBodyPoseInWorld(context, load).translation()
              - plant.EvalBodyPoseInWorld(context, platform).translation())
    np.testing.assert_allclose(offset, [*OFFSET, 0.0], atol=1e-12)


@pytest.mark.parametrize("model", ["redundant", "continuous_plant"])
def test_ideal_joints_carry_the_offset_without_a_tilt(model):
    """The rigid models' platform only translates, so the load's place does
    not enter the 1-DOF motion: h(t) is the centred run's to round-off,
    and the platform stays level."""
    from lift_drake.simulation import simulate

    centred = simulate(load_scenario("B1").replace(model=model,
                                                    duration=1.0))
    run = simulate(_eccentric(load_scenario("B1").replace(model=model,
                                                          duration=1.0)))
    assert np.abs(run["h"] - centred["h"]).max() < 1e-9
    if "platform_tilt" in run.signals:
        assert run["platform_tilt"].max() < 1e-12


def test_eccentric_statics_balance_with_the_payloads_moment():
    """Newton-Euler of the platform at rest with the payload off its
    centroid: the joints' forces balance the weight, their moments about
    the centroid the payload's weight times its offset (eq. 113's weight
    through the payload point, the term the offset adds)."""
    lift = LiftParameters()
    lift.load.offset_x, lift.load.offset_y = OFFSET
    loads = static_loads(lift, 0.6)
    assert loads.residual < 1e-12
    on_platform = [f for f in loads.forces if f.body == "platform"]
    weight = np.array([0.0, 0.0, -lift.g])
    platform = next(b for b in lift_mechanism(lift, 0.6).bodies
                    if b.name == "platform")
    scale = max(np.linalg.norm(f.force) for f in loads.forces)
    force = sum(f.force for f in on_platform) + platform.total_mass * weight
    moment = sum(f.moment for f in on_platform) + np.cross(
        [*OFFSET, 0.0], lift.inertia.load_mass * weight)
    assert np.abs(force).max() < 1e-9 * scale
    assert np.abs(moment).max() < 1e-9 * scale * lift.L
    # The offset's moment is real: without it the moments would not close.
    assert np.abs(sum(f.moment for f in on_platform)).max() > 1e3


# --- the compliant load mount (lift.load.tilt_stiffness) ------------------

STIFFNESS = 2e6         # N m/rad: 2000 kg 0.1 m off centre tilts ~1 mrad


def _static_roll(lift) -> float:
    """The mount's roll at rest for a load offset along Y only, from its
    potential m g e_y sin(phi) + k phi^2 / 2 (the load's centre of mass in
    the pivot's plane, the pitch 0 by symmetry): k phi = -m g e_y cos(phi),
    solved here independently of Drake."""
    from scipy.optimize import brentq

    m, g, e = lift.inertia.load_mass, lift.g, lift.load.offset_y
    k = lift.load.tilt_stiffness
    return brentq(lambda phi: k * phi + m * g * e * math.cos(phi), -1, 1,
                  xtol=1e-15)


def _tilting(model, offset_y, offset_x=0.0, duration=3.0):
    scenario = load_scenario("B1").replace(model=model, duration=duration)
    scenario.lift.load.offset_x = offset_x
    scenario.lift.load.offset_y = offset_y
    scenario.lift.load.tilt_stiffness = STIFFNESS
    return scenario.validate()


@pytest.mark.parametrize("model", ["plant", "continuous_plant"])
def test_an_eccentric_load_tilts_the_platform_by_its_moment(model):
    """At rest (t = 0, the mount settled by Newton's method) the platform's
    tilt is the closed form's to 1e-9 relative (Newton's tolerance); after
    the whole motion of B1 and its settling (3 s; the mount's 5 % damped
    mode, 148 to 72 rad/s for these offsets, has decayed by e^-9 at
    least) to 1e-3 relative plus the
    platform's own 1e-5 rad (the SAP closures' compliance tilts even a
    centred platform by 5.3e-6 rad). The tilt grows with the offset, in
    proportion to it (1 % here: cos(phi) and the moment arm's change)."""
    from lift_drake.simulation import simulate

    tilts = []
    for offset in (0.1, 0.2, 0.4):
        scenario = _tilting(model, offset)
        expected = abs(_static_roll(scenario.lift))
        run = simulate(scenario)
        tilt = run["platform_tilt"]
        assert tilt[0] == pytest.approx(expected, rel=1e-9)
        assert abs(tilt[-1] - expected) < 1e-3 * expected + 1e-5
        assert expected == pytest.approx(
            scenario.lift.inertia.load_mass * scenario.lift.g * offset
            / STIFFNESS, rel=1e-2)
        # During the motion the load's inertia adds to its weight.
        assert tilt.max() > 2 * expected
        tilts.append((tilt[0], tilt.max()))
    at_rest, peak = np.array(tilts).T
    assert np.all(np.diff(at_rest) > 0) and np.all(np.diff(peak) > 0)


@pytest.mark.parametrize("offset", [(0.0, 0.3), (0.0, -0.3), (0.3, 0.0),
                                    (-0.3, 0.0), (0.2, 0.3)])
def test_the_platform_tilts_toward_the_load(offset):
    """The load's side goes down: its centre of mass sits below the
    mount's pivot by about (m g / k) |e|^2 (first order in the tilt), for
    each direction of the offset; the level mount (k inf) keeps it at the
    pivot's height."""
    from lift_drake.models import make_model

    scenario = _tilting("plant", offset[1], offset[0])
    model = make_model(scenario)
    context = model.CreateDefaultContext()
    model.SetLiftParameters(context, scenario.lift)
    model.SetRestState(context, scenario.start_height)
    plant = model.lift.plant
    own = plant.GetMyContextFromRoot(context)
    drop = (plant.EvalBodyPoseInWorld(own, plant.GetBodyByName("load"))
            .translation()[2] - plant.EvalBodyPoseInWorld(
                own, plant.GetBodyByName("platform")).translation()[2])
    m, g = scenario.lift.inertia.load_mass, scenario.lift.g
    expected = -m * g * (offset[0] ** 2 + offset[1] ** 2) / STIFFNESS
    # First order in the tilt (~3e-3 rad): relative error ~1e-2.
    assert drop == pytest.approx(expected, rel=2e-2)
    assert drop < 0


@pytest.mark.parametrize("model", ["minimal", "redundant"])
def test_a_welded_load_model_refuses_a_compliant_mount(model):
    scenario = load_scenario("B1").replace(model=model)
    scenario.lift.load.tilt_stiffness = STIFFNESS
    with pytest.raises(UserError, match=(
            f"lift.load.tilt_stiffness = 2e\\+06 N m/rad is invalid for "
            f"model '{model}', whose load is welded to a rigid platform "
            "\\(inf only\\): a tilting load needs plant, continuous_plant")):
        scenario.validate()


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan])
def test_a_tilt_stiffness_must_be_positive(value):
    lift = LiftParameters()
    lift.load.tilt_stiffness = value
    with pytest.raises(UserError, match=(
            f"load.tilt_stiffness = {value!r} is invalid: must be a number "
            "> 0 \\(N m/rad; inf: a rigid platform\\)")):
        lift.validate()


def test_the_mount_is_two_springs_in_the_sdf():
    """The SDF's mount: a massless gimbal, roll about X then pitch about Y,
    each a RevoluteSpring of k_t with the damping of the ratio; the
    continuous plant's closures leave them free (3 independent
    coordinates: the lift's and the mount's two)."""
    from pydrake.multibody.tree import ForceElementIndex, RevoluteSpring

    from lift_drake.models.continuous_plant import ContinuousPlantLiftModel
    from lift_drake.sdf_model import MOUNT_JOINTS, mount_damping

    scenario = _tilting("continuous_plant", 0.2)
    model = ContinuousPlantLiftModel(scenario.lift)
    plant = model.chain.plant
    springs = [plant.get_force_element(ForceElementIndex(i))
               for i in range(plant.num_force_elements())]
    springs = [s for s in springs if isinstance(s, RevoluteSpring)]
    assert sorted(s.joint().name() for s in springs) == sorted(MOUNT_JOINTS)
    assert all(s.default_stiffness() == STIFFNESS for s in springs)
    damping = [plant.GetJointByName(name).default_damping()
               for name in MOUNT_JOINTS]
    assert damping == pytest.approx(mount_damping(
        scenario.lift, scenario.lift.inertia.load_mass), rel=1e-12)
    assert plant.GetBodyByName("mount_gimbal").default_mass() == 0
    assert len(model.chain.partition.independent_coordinates) == 3


@pytest.mark.parametrize("model", ["plant", "continuous_plant"])
def test_a_reused_diagram_tilts_as_a_new_one(model):
    """The mount's damping follows the load mass through the context: a
    diagram built for 1000 kg and run with 2000 kg gives the run of a
    diagram built for 2000 kg, to the last bit (a sweep's result must not
    depend on which case a worker built its diagram for)."""
    from lift_drake.diagram import build_diagram
    from lift_drake.simulation import simulate

    heavy = _tilting(model, 0.3, duration=0.5)
    light = heavy.replace(name="light")
    light.lift.inertia.load_mass = 1000.0
    reused = simulate(heavy, lift_diagram=build_diagram(light.validate()))
    fresh = simulate(heavy)
    for name in ("h", "platform_tilt"):
        np.testing.assert_array_equal(reused[name], fresh[name])
    assert fresh["platform_tilt"].max() > 1e-3


def test_a_mount_too_stiff_for_the_sap_step_is_refused():
    """SAP steps the springs explicitly, stable while omega dt < 2: the
    limit is k_t = (2 / dt)^2 I, I the lighter axis's inertia (the pitch
    axis here, the platform's own 129.4 kg m^2 with the load off centre
    along Y only); k_t = 1e9 N m/rad at 1 ms would diverge within 6 ms.
    Half the step admits it; the continuous plant has no limit."""
    from lift_drake.sdf_model import mount_inertias

    scenario = _tilting("plant", 0.3)
    scenario.lift.load.tilt_stiffness = 1e9
    limit = (2 / 1e-3) ** 2 * min(mount_inertias(
        scenario.lift, scenario.lift.inertia.load_mass))
    with pytest.raises(UserError, match=(
            "lift.load.tilt_stiffness = 1e\\+09 N m/rad is too stiff for "
            "plant.time_step = 0.001 s: .* needs k_t <= "
            + re.escape(f"{limit:.3g}") + " N m/rad at this step, or a step "
            "<= 0.000719 s")):
        scenario.validate()
    scenario.plant.time_step = 5e-4
    scenario.validate()
    scenario.replace(model="continuous_plant").validate()
