"""An eccentric load (``lift.load``): where each model puts it, and what a
model of ideal joints makes of it."""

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
