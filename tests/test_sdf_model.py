import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from lift_drake.parameters import LiftParameters
from lift_drake.paths import LIFT_SDF
from lift_drake.sdf_model import lift_sdf_text


def test_shipped_sdf_is_generated_from_paper_values():
    # Regenerate with `lift-drake write-sdf --out sdf/scissor_lift.sdf`
    # when the generator changes.
    assert LIFT_SDF.read_text() == lift_sdf_text(LiftParameters())


def test_sdf_follows_parameters():
    params = LiftParameters()
    params.inertia.load_mass = 500.0
    params.physical.viscous_damping = 42.0
    root = ET.fromstring(lift_sdf_text(params))
    model = root.find("model")
    load = model.find("link[@name='load']")
    assert float(load.find("inertial/mass").text) == 500.0
    dampings = [float(e.text) for e in model.iter("damping")]
    assert dampings == [42.0] * 4
    # Exactly one joint without a zero effort limit: the actuated slider.
    unlimited = [j.get("name") for j in model.findall("joint")
                 if j.get("type") != "fixed"
                 and j.find("axis/limit/effort") is None]
    assert unlimited == ["slider_A"]
    assert len(model.findall("{http://drake.mit.edu}ball_constraint")) == 5


def test_the_sdf_loads_by_package_url(tmp_path, monkeypatch):
    """package://lift_drake/scissor_lift.sdf through Drake's package map,
    from an unrelated working folder."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    from lift_drake.paths import LIFT_SDF_URL, add_package_map

    monkeypatch.chdir(tmp_path)
    plant = MultibodyPlant(1e-3)
    parser = Parser(plant)
    add_package_map(parser.package_map())
    add_package_map(parser.package_map())        # idempotent
    parser.AddModels(url=LIFT_SDF_URL)
    plant.Finalize()
    assert plant.num_positions() == 9
    assert plant.GetBodyByName("load").default_mass() == 2000.0


def test_n_stage_sdf_tree_and_closures():
    """Three stages with a cylinder: 17 links besides the ground and the
    load, 17 tree joints (per pantograph O, A's slider and pivot, two pins
    per stage above the first, B's slider; the front also D) and 9 ball
    closures (E_k per stage and B per pantograph, and D'), the cylinder's
    two ground pivots actuated; a plant parsed from it has one degree of
    freedom: 17 positions less 2 x 8 independent closure equations."""
    from lift_drake.models.plant import LiftPlant
    from lift_drake.scenario import load_scenario
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    lift = load_scenario("N3_cylinder").lift
    text = lift_sdf_text(lift)
    model = ET.fromstring(text).find("model")
    assert len(model.findall("link")) == 17 + 2
    moving = [j for j in model.findall("joint") if j.get("type") != "fixed"]
    assert len(moving) == 17
    unlimited = [j.get("name") for j in moving
                 if j.find("axis/limit/effort") is None]
    assert unlimited == ["pivot_O", "pivot_O_rear"]
    assert len(model.findall("{http://drake.mit.edu}ball_constraint")) == 9
    plant = MultibodyPlant(1e-3)
    Parser(plant).AddModelsFromString(text, "sdf")
    plant.Finalize()
    lift_plant = LiftPlant(plant, None, lift)
    context = plant.CreateDefaultContext()
    theta = lift.theta_of_height(2.0)
    q = lift_plant.consistent_positions(2.0)
    plant.SetPositions(context, q)
    assert lift_plant.constraint_violations(context).max() < 1e-14
    J = lift_plant.constraint_jacobian(context)
    assert plant.num_positions() - np.linalg.matrix_rank(J, 1e-9) == 1
    # The joints' zero is h_0: pivots move by theta - theta_0, the pins
    # between stages by twice that, the sliders by s - s_0.
    dtheta = theta - lift.theta_0
    for name, expected in (("pivot_O", dtheta), ("pivot_A", dtheta),
                           ("pin_C1", 2 * dtheta), ("pin_F2_rear", 2 * dtheta),
                           ("slider_A", lift.L * math.cos(theta) - lift.s_0)):
        joint = plant.GetJointByName(name)
        assert q[joint.position_start()] == pytest.approx(expected, abs=1e-12)
