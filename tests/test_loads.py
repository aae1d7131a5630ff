"""Joint loads of the paper's lift: static balance, the planar free-body
check, the dynamic loads at rest, front and rear.

Tolerances: the static solve is a least-squares solve of 63 equations
in 79 multipliers (condition ~1e4 at h_0 = 0.3 m): its residual and every
balance are round-off, 1e-15 to 1e-12 relative measured, checked at 1e-9
as the issue asks."""

import json

import numpy as np
import pytest

from lift_drake.errors import UserError
from lift_drake.loads import (GROUND, PLANAR_JOINTS, planar_loads,
                              static_loads)
from lift_drake.mechanism import lift_mechanism
from lift_drake.parameters import LiftParameters

HEIGHTS = (0.3, 0.45, 0.6, 0.8, 1.0)


@pytest.fixture(scope="module")
def lift():
    return LiftParameters()


def _on_body_i(loads) -> dict:
    """joint -> the force it applies to its body i (listed first)."""
    forces = {}
    for f in loads.forces:
        forces.setdefault(f.joint, f.force)
    return forces


def _by_body(loads):
    bodies = {}
    for f in loads.forces:
        bodies.setdefault(f.body, []).append(f)
    return bodies


@pytest.mark.parametrize("actuation", ["front", "shared"])
def test_every_body_balances(lift, actuation):
    """Newton-Euler at rest, body by body: the joints' forces and moments,
    the weight (with the payload on the platform) and the actuator."""
    mechanism = lift_mechanism(lift, 0.6)
    loads = static_loads(lift, 0.6, actuation)
    assert loads.residual < 1e-12
    bodies = _by_body(loads)
    scale = max(np.linalg.norm(f.force) for f in loads.forces)
    g = np.array([0.0, 0.0, -lift.g])
    for body in mechanism.bodies:
        force = sum(f.force for f in bodies[body.name]) + body.total_mass * g
        moment = sum(f.moment for f in bodies[body.name])
        if body.name == "front_bottom_roller" or (
                actuation == "shared" and body.name == "rear_bottom_roller"):
            share = 0.5 if actuation == "shared" else 1.0
            force[0] += share * loads.actuator_force   # at the centroid
        assert np.abs(force).max() < 1e-9 * scale, body.name
        assert np.abs(moment).max() < 1e-9 * scale * lift.L, body.name


def test_ground_carries_the_weight_and_balances_the_actuator(lift):
    mechanism = lift_mechanism(lift, 0.6)
    loads = static_loads(lift, 0.6)
    on_ground = sum(f.force for f in loads.forces if f.body == GROUND)
    weight = sum(b.total_mass for b in mechanism.bodies) * lift.g
    # What the ground receives: the weight down, and the actuator's
    # reaction (the actuator pushes the roller off the ground's frame).
    assert on_ground[2] == pytest.approx(-weight, rel=1e-9)
    assert on_ground[0] == pytest.approx(loads.actuator_force, rel=1e-9)
    assert abs(on_ground[1]) < 1e-9 * weight


@pytest.mark.parametrize("height", HEIGHTS)
def test_planar_free_bodies_agree(lift, height):
    """The front pantograph plus its rear twin in the plane (x, z): what
    rigid statics fixes whatever the front/rear split; with the actuator on
    both rollers, each pantograph alone (the symmetric split)."""
    front = _on_body_i(static_loads(lift, height))
    planar = planar_loads(lift, height, pantographs=2)
    assert planar["residual"] < 1e-12
    scale = max(np.linalg.norm(v) for k, v in planar.items()
                if k != "residual")
    for joint in PLANAR_JOINTS:
        rear = joint.replace("_", "'_", 1) if "_" in joint else joint + "'"
        total = (front[joint] + front[rear])[[0, 2]]
        np.testing.assert_allclose(total, planar[joint], rtol=0,
                                   atol=1e-9 * scale)
    shared = _on_body_i(static_loads(lift, height, "shared"))
    one = planar_loads(lift, height, pantographs=1)
    for joint in PLANAR_JOINTS:
        np.testing.assert_allclose(shared[joint][[0, 2]], one[joint],
                                   rtol=0, atol=1e-9 * scale)
        assert abs(shared[joint][1]) < 1e-9 * scale     # nothing across


def test_front_and_rear_are_equal_when_both_rollers_push(lift):
    forces = {(f.joint, f.body): f.force
              for f in static_loads(lift, 0.6, "shared").forces}
    scale = max(np.linalg.norm(v) for v in forces.values())
    for (joint, body), force in forces.items():
        if "'" in joint or body == GROUND:
            continue
        twin = (joint.replace("_", "'_", 1) if "_" in joint
                else joint + "'", body.replace("front", "rear"))
        np.testing.assert_allclose(forces[twin], force, rtol=0,
                                   atol=1e-9 * scale)


def test_paper_actuation_loads_the_front_more(lift):
    """The paper's actuator pushes the front roller only: the rear
    pantograph is held through the platform, its roller A' carries no
    horizontal force, and only the front/rear sums are fixed by statics."""
    loads = static_loads(lift, 0.6)
    forces = _on_body_i(loads)
    assert forces["A"][0] == pytest.approx(loads.actuator_force, rel=1e-9)
    assert abs(forces["A'"][0]) < 1e-9 * abs(loads.actuator_force)
    assert loads.determinate[("A", "front_right_bar")][0]
    assert not loads.determinate[("O", "front_left_bar")].any()


def test_dynamic_loads_at_rest_equal_the_static_ones(lift):
    """B1 on the redundant model: 6 s, at rest at h_e well before the end
    (the slowest pole, -8.4 rad/s, leaves e^(-8.4 x 2.5) ~ 1e-9 of the
    motion by then; the integrator's accuracy is 1e-8): the recorded
    joint forces at the end are the static ones at h_e to 1e-6 relative
    (4e-9 N of 2e4 N measured)."""
    from lift_drake.scenario import load_scenario
    from lift_drake.simulation import simulate

    scenario = load_scenario("B1").replace(model="redundant", duration=6.0,
                                           record_loads=True)
    run = simulate(scenario)
    at_rest = run.signals["joint_forces"][-1].reshape(-1, 3)
    static = {}
    for f in static_loads(lift, 1.0).forces:
        static.setdefault(f.joint, f.force)      # body i first
    expected = np.array(list(static.values()))
    np.testing.assert_allclose(at_rest, expected, rtol=0,
                               atol=1e-6 * np.abs(expected).max())


def test_record_loads_needs_a_model_that_gives_them():
    from lift_drake.scenario import load_scenario

    with pytest.raises(UserError, match="record_loads is invalid for model "
                       "'minimal'.*use one of plant, redundant, "
                       "continuous_plant"):
        load_scenario("A1").replace(record_loads=True).validate()


def test_loads_command(tmp_path):
    from lift_drake.cli import main

    assert main(["loads", "B1", "--duration", "0.3", "--points", "5",
                 "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "loads_summary.json").read_text())
    assert summary["most_loaded"] == "A"
    entry = summary["joints"]["A"]
    assert entry["amplification"] == pytest.approx(
        entry["dynamic_peak"] / entry["static_max"])
    header = (tmp_path / "loads_run.csv").read_text().splitlines()[0]
    assert header == "time,joint,body,fx,fy,fz,magnitude"
    static = (tmp_path / "loads_static.csv").read_text().splitlines()
    # Per height: 14 joints on body i, 10 on a moving body j, 4 on the
    # ground, and the actuator.
    assert len(static) == 1 + 5 * (14 + 10 + 4 + 1)
    for name in ("loads_static.png", "loads_run.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    assert main(["loads", "B1", "--heights", "1.5", "--out",
                 str(tmp_path)]) == 2


def test_loads_on_a_model_without_joint_forces_is_refused(tmp_path, capsys):
    from lift_drake.cli import main

    assert main(["loads", "B1", "--model", "minimal", "--out",
                 str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        "lift-drake: error: --model 'minimal' is invalid: it gives no joint "
        "forces; use one of plant, redundant, continuous_plant")
    assert not (tmp_path / "out").exists()


TWINS = {"continuous_plant": (("E", "E'"), ("B", "B'")),
         "plant": (("O", "O'"), ("A", "A'"), ("A_guide", "A'_guide"),
                   ("B_guide", "B'_guide"))}


@pytest.mark.parametrize("model, tolerance", [
    # Exact closures, accuracy 1e-8, at rest after 2.5 s of settling.
    ("continuous_plant", 1e-6),
    # SAP: the loop settles 3e-6 m off h_e, which leaves the actuator
    # k_c x 1e-7 m = 0.13 N off eq. 39 (7e-6 relative measured).
    ("plant", 1e-4)])
@pytest.mark.parametrize("case", ["B1", "A1_cylinder"])
def test_plant_loads_at_rest_sum_to_the_static_ones(model, tolerance, case):
    """The SDF plants' own joint forces (the continuous plant's closure
    multipliers; the SAP plant's tree-joint reactions) at rest at the end
    of B1: each model splits the load between front and rear its own way
    (statics does not fix the split), so their front + rear sums in the
    pantographs' plane are compared with the redundant static solution."""
    from lift_drake.scenario import load_scenario
    from lift_drake.simulation import simulate

    scenario = load_scenario(case)
    lift = scenario.lift
    # With the cylinder, the SAP plant applies its pin force on bar a_1 as
    # a torque on pivot O: TreeJointForces takes it out of O's reaction.
    run = simulate(scenario.replace(model=model, duration=6.0,
                                    record_loads=True))
    columns = run.signal_columns[model_signal(model)][::3]
    forces = dict(zip((c.rsplit(".", 1)[0] for c in columns),
                      run.signals[model_signal(model)][-1].reshape(-1, 3)))
    static = _on_body_i(static_loads(lift, 1.0))
    scale = max(np.linalg.norm(f) for f in static.values())
    for front, rear in TWINS[model]:
        np.testing.assert_allclose(
            (forces[front] + forces[rear])[[0, 2]],
            (static[front] + static[rear])[[0, 2]], rtol=0,
            atol=tolerance * scale)


def model_signal(model):
    from lift_drake.models import model_class

    return model_class(model).load_signals[0]


def test_a_support_that_would_have_to_pull_is_flagged():
    """The paper's lift at rest: its front and rear bottom guides
    together push up at every height, so nothing is a sure lift-off (the
    minimum-norm split leaves the rear share pulling below 0.65 m, which
    rigid statics do not determine: flagged as possible only). A
    ground-pinned cylinder (N3_cylinder) pulls both bottom rollers down,
    which a floor cannot: both bottom guides are flagged from h_0 with the
    force the statics give there; the top rollers (the platform resting
    on them) are not."""
    from lift_drake.loads import ONE_SIDED, static_loads, static_rows, summary
    from lift_drake.scenario import load_scenario

    def table(name):
        lift = load_scenario(name).lift
        heights = np.linspace(lift.physical.initial_height,
                              lift.physical.final_height, 5)
        statics = [static_loads(lift, h) for h in heights]
        return statics, summary(static_rows(statics))["joints"]

    _, paper = table("B1")
    for joint in ONE_SIDED:
        off = paper[joint]["lifts_off_statics"]
        assert off is None or off["determined"] is None
    assert paper["A'_guide"]["lifts_off_statics"]["at"] == 0.3
    statics, cylinder = table("N3_cylinder")
    for joint in ("A_guide", "A'_guide"):
        off = cylinder[joint]["lifts_off_statics"]
        assert off is not None
        assert off["at"] == off["determined"] == statics[0].height
        fz = [f.force[2] for s in statics for f in s.forces
              if f.joint == joint and f.body == cylinder[joint]["body"]]
        assert off["fz"] == min(fz) < 0
    for joint in ("B_guide", "B'_guide"):
        assert cylinder[joint]["lifts_off_statics"] is None
