import xml.etree.ElementTree as ET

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
