"""The SDF plant against the paper's tables and the minimal model."""

import math

import numpy as np
import pytest
from pydrake.math import RotationMatrix
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from lift_drake.design import equilibrium_force_at_height
from lift_drake.parameters import LiftParameterError
from pydrake.multibody.tree import BodyIndex

from lift_drake.models.plant import AddLiftPlant, PlantConfigError

HEIGHTS = (0.1, 0.3, 0.6, 1.0, 1.15)


@pytest.fixture
def lift(paper):
    builder = DiagramBuilder()
    lift = AddLiftPlant(builder, paper)
    diagram = builder.Build()
    lift.diagram = diagram
    return lift


def plant_context(lift):
    context = lift.diagram.CreateDefaultContext()
    return context, lift.plant.GetMyContextFromRoot(context)


def test_one_degree_of_freedom(lift):
    _, context = plant_context(lift)
    n_q = lift.plant.num_positions()
    assert n_q == 9
    for h in HEIGHTS:
        lift.set_height(context, h)
        J = lift.constraint_jacobian(context)
        sv = np.linalg.svd(J, compute_uv=False)
        # A clear gap: the 8 nonzero singular values are O(0.1-1), the
        # ninth is round-off.
        assert sv[n_q - 2] > 1e-2 and sv[n_q - 1] < 1e-12
        assert np.linalg.matrix_rank(J, tol=1e-9) == n_q - 1


def _euler_xyz(a, b, c):
    return (RotationMatrix.MakeXRotation(a) @ RotationMatrix.MakeYRotation(b)
            @ RotationMatrix.MakeZRotation(c)).matrix()


def table4(p):
    """Table 4, typed in again: (centroid, Euler angles X-Y-Z)."""
    h0, s0, th0, L, W = 0.3, p.s_0, p.theta_0, 1.2, 1.0
    hp = math.pi / 2
    return {
        "front_left_bar": ((s0 / 2, 0, h0 / 2), (hp, 0, th0)),
        "front_right_bar": ((s0 / 2, 0, h0 / 2), (hp, 0, -th0)),
        "rear_left_bar": ((s0 / 2, W, h0 / 2), (hp, 0, th0)),
        "rear_right_bar": ((s0 / 2, W, h0 / 2), (hp, 0, -th0)),
        "platform": ((L / 2, W / 2, h0), (hp, 0, 0)),
        "front_bottom_roller": ((s0, 0, 0), (hp, hp, 0)),
        "front_top_roller": ((s0, 0, h0), (hp, hp, 0)),
        "rear_bottom_roller": ((s0, W, 0), (hp, hp, 0)),
        "rear_top_roller": ((s0, W, h0), (hp, hp, 0)),
    }


def test_masses_and_inertias_tables_1_2(lift):
    bar = (14.148, (4.981e-3, 1.698, 1.702))
    roller = (0.741, (1.482e-4, 4.213e-4, 4.213e-4))  # docs/modeling.md
    expected = {"front_left_bar": bar, "front_right_bar": bar,
                "rear_left_bar": bar, "rear_right_bar": bar,
                "platform": (848.88, (71.193, 199.7, 129.4)),
                "front_bottom_roller": roller, "front_top_roller": roller,
                "rear_bottom_roller": roller, "rear_top_roller": roller,
                "load": (2000.0, (0, 0, 0))}
    for name, (mass, moments) in expected.items():
        body = lift.plant.GetBodyByName(name)
        inertia = body.default_spatial_inertia()
        assert inertia.get_mass() == pytest.approx(mass, rel=1e-15)
        assert np.allclose(inertia.get_com(), 0, atol=1e-15)  # central
        I = inertia.CalcRotationalInertia().CopyToFullMatrix3()
        # Drake stores I / m (unit inertia): round-off of a few eps of the
        # largest moment.
        np.testing.assert_allclose(I, np.diag(moments), rtol=1e-12,
                                   atol=1e-14 * max(moments))


def test_default_configuration_is_table4(lift, paper):
    _, context = plant_context(lift)
    for name, (position, euler) in table4(paper).items():
        X = lift.plant.EvalBodyPoseInWorld(
            context, lift.plant.GetBodyByName(name))
        np.testing.assert_allclose(X.translation(), position, atol=1e-14)
        np.testing.assert_allclose(X.rotation().matrix(), _euler_xyz(*euler),
                                   atol=1e-14)


# Table 6, typed in again: (body i, u_i, v_i, body j, u_j, v_j, type), with
# L_b = L = 1.2, L_5 = 1.35, W_5 = W = 1.
L, L5, W5 = 1.2, 1.35, 1.0
TABLE6 = [
    ("front_left_bar", (-L / 2, 0, 0), (0, 0, 1), None, (0, 0, 0), (0, 1, 0), "R"),
    ("front_right_bar", (L / 2, 0, 0), (0, 0, 1), "front_bottom_roller", (0, 0, 0), (1, 0, 0), "R"),
    ("front_bottom_roller", (0, 0, 0), (0, 0, 1), None, (L, 0, 0), (1, 0, 0), "P"),
    ("front_left_bar", (L / 2, 0, 0), (0, 0, 1), "front_top_roller", (0, 0, 0), (1, 0, 0), "R"),
    ("front_top_roller", (0, 0, 0), (0, 0, 1), "platform", (L5 / 2, 0, W5 / 2), (1, 0, 0), "P"),
    ("front_right_bar", (-L / 2, 0, 0), (0, 0, 1), "platform", (-L / 2, 0, W5 / 2), (0, 0, 1), "R"),
    ("front_left_bar", (0, 0, 0), (0, 0, 1), "front_right_bar", (0, 0, 0), (0, 0, 1), "R"),
    ("rear_left_bar", (-L / 2, 0, 0), (0, 0, 1), None, (0, W5, 0), (0, 1, 0), "R"),
    ("rear_right_bar", (L / 2, 0, 0), (0, 0, 1), "rear_bottom_roller", (0, 0, 0), (1, 0, 0), "R"),
    ("rear_bottom_roller", (0, 0, 0), (0, 0, 1), None, (L, W5, 0), (1, 0, 0), "P"),
    ("rear_left_bar", (L / 2, 0, 0), (0, 0, 1), "rear_top_roller", (0, 0, 0), (1, 0, 0), "R"),
    ("rear_top_roller", (0, 0, 0), (0, 0, 1), "platform", (L5 / 2, 0, -W5 / 2), (1, 0, 0), "P"),
    ("rear_right_bar", (-L / 2, 0, 0), (0, 0, 1), "platform", (-L / 2, 0, -W5 / 2), (0, 0, 1), "R"),
    ("rear_left_bar", (0, 0, 0), (0, 0, 1), "rear_right_bar", (0, 0, 0), (0, 0, 1), "R"),
]


def _world(lift, context, body, u, v):
    if body is None:  # ground = world
        return np.array(u, float), np.array(v, float)
    X = lift.plant.EvalBodyPoseInWorld(context, lift.plant.GetBodyByName(body))
    return X.multiply(np.array(u, float)), X.rotation().multiply(
        np.array(v, float))


@pytest.mark.parametrize("height", HEIGHTS)
def test_joint_placements_table6(lift, height):
    """Every joint of Table 6, tree joint or closure, holds at any height:
    revolute points coincide and axes are parallel; prismatic points lie on
    the guide and the slide axis is the guide direction."""
    _, context = plant_context(lift)
    lift.set_height(context, height)
    for body_i, u_i, v_i, body_j, u_j, v_j, kind in TABLE6:
        r_i, a_i = _world(lift, context, body_i, u_i, v_i)
        r_j, a_j = _world(lift, context, body_j, u_j, v_j)
        if kind == "R":
            np.testing.assert_allclose(r_i, r_j, atol=1e-13)
            assert np.linalg.norm(np.cross(a_i, a_j)) < 1e-13
        else:
            d = r_i - r_j
            assert np.linalg.norm(np.cross(d, a_j)) < 1e-13
            # the roller's local z (Table 6 v_i) runs along the guide
            assert np.linalg.norm(np.cross(a_i, a_j)) < 1e-13


@pytest.mark.parametrize("height", np.linspace(0.1, 1.15, 8))
def test_kinematics(lift, paper, height):
    _, context = plant_context(lift)
    lift.set_height(context, height)
    theta, theta_dot, h, h_dot, s, s_dot = lift.lift_state(context)
    assert theta == pytest.approx(math.asin(height / paper.L), abs=1e-14)
    assert h == pytest.approx(paper.L * math.sin(theta), abs=1e-14)
    assert s == pytest.approx(paper.L * math.cos(theta), abs=1e-14)
    assert (theta_dot, h_dot, s_dot) == (0, 0, 0)
    assert lift.constraint_violations(context).max() < 1e-14
    assert np.abs(lift.platform_tilt(context)).max() < 1e-14


@pytest.mark.parametrize("height", HEIGHTS)
def test_statics_force_balance(lift, paper, height):
    """Rigid statics: with F_c of eq. (39), gravity and the actuator force
    are balanced by loop-closure forces alone, J^T lambda = -(tau_g + B u),
    to round-off; a 0.1 % force error leaves a residual of newtons."""
    _, context = plant_context(lift)
    lift.set_height(context, height)
    plant = lift.plant
    tau_g = plant.CalcGravityGeneralizedForces(context)
    B = plant.MakeActuationMatrix()
    J = lift.constraint_jacobian(context)

    def residual(force):
        rhs = -(tau_g + B @ [force])
        lam = np.linalg.lstsq(J.T, rhs, rcond=None)[0]
        return np.abs(J.T @ lam - rhs).max()

    F = equilibrium_force_at_height(paper, height)
    scale = np.abs(tau_g).max()        # about 1.7e4 N m
    assert residual(F) < 1e-12 * scale
    assert residual(1.001 * F) > 1e-5 * scale


@pytest.mark.parametrize("height", HEIGHTS)
def test_statics_short_hold(lift, paper, height):
    """SAP statics: held by the eq. (39) force for 0.2 s the plant stays put
    up to the constraints' sag (about 1e-6 m at 1 ms), which the open-loop
    instability (e-folding 0.1-0.2 s, docs/modeling.md) amplifies at most ~50x in
    0.2 s; a 1 % force error moves it by over 1e-3 m."""

    def drift(scale):
        context, pc = plant_context(lift)
        lift.set_height(pc, height)
        lift.plant.get_actuation_input_port().FixValue(
            pc, [scale * equilibrium_force_at_height(paper, height)])
        simulator = Simulator(lift.diagram, context)
        deviations = []
        for t in np.arange(0.02, 0.2001, 0.02):
            simulator.AdvanceTo(t)
            deviations.append(lift.lift_state(pc)[2] - height)
        return np.abs(deviations).max()

    assert drift(1.0) < 1e-4
    assert drift(1.01) > 1e-3


def test_bad_inputs(lift, paper):
    _, context = plant_context(lift)
    with pytest.raises(LiftParameterError, match=r"height = 1.3 m"):
        lift.set_height(context, 1.3)
    with pytest.raises(LiftParameterError, match=r"height = -0.1 m"):
        lift.set_height(context, -0.1)
    paper.inertia.bar_mass = -1.0
    with pytest.raises(LiftParameterError, match="inertia.bar_mass"):
        AddLiftPlant(DiagramBuilder(), paper)


@pytest.mark.parametrize("config, match", [
    (MultibodyPlantConfig(time_step=0.0, discrete_contact_approximation="sap"),
     "time_step = 0.0"),
    (MultibodyPlantConfig(time_step=1e-3,
                          discrete_contact_approximation="tamsi"),
     "'tamsi'"),
])
def test_bad_plant_config(paper, config, match):
    with pytest.raises(PlantConfigError, match=match):
        AddLiftPlant(DiagramBuilder(), paper, config)


def test_constraint_violations_at_arbitrary_states(lift, paper):
    """The vectorized closure points against the points transformed one by
    one from Drake's body poses and sdf_model.ball_constraints."""
    from lift_drake.sdf_model import ball_constraints

    _, context = plant_context(lift)
    rng = np.random.default_rng(3)
    for _ in range(5):   # arbitrary (inconsistent) states
        lift.plant.SetPositions(context, rng.normal(size=9) * 0.1)
        lift.plant.SetVelocities(context, rng.normal(size=9))
        expected = []
        for name_A, p_AP, name_B, p_BQ in ball_constraints(paper):
            X_A = lift.plant.EvalBodyPoseInWorld(
                context, lift.plant.GetBodyByName(name_A))
            X_B = lift.plant.EvalBodyPoseInWorld(
                context, lift.plant.GetBodyByName(name_B))
            expected.append(np.linalg.norm(
                X_A.multiply(np.array(p_AP, float))
                - X_B.multiply(np.array(p_BQ, float))))
        assert max(expected) > 1e-3      # the state really is inconsistent
        np.testing.assert_allclose(lift.constraint_violations(context),
                                   expected, rtol=1e-12, atol=1e-15)
        x = lift.plant.GetPositionsAndVelocities(context)
        batch = lift.outputs_from_states(np.vstack([x, x]))
        # lift_state and platform_tilt read Drake's own body poses and
        # velocities; the batch computes them with TreeKinematics.
        np.testing.assert_allclose(batch["lift_state"][1],
                                   lift.lift_state(context), rtol=1e-12,
                                   atol=1e-14)
        assert batch["platform_tilt"][0, 0] == pytest.approx(
            np.abs(lift.platform_tilt(context)).max(), rel=1e-12)
        assert batch["constraint_violation"][0, 0] == pytest.approx(
            max(expected), rel=1e-12)
        # One state through Drake's kinematics (what the ports compute):
        # the batch's values, to the kinematics' round-off (below).
        one = lift.outputs_of_state(x)
        assert one.keys() == batch.keys()
        for name, values in batch.items():
            np.testing.assert_allclose(one[name][0], values[0], rtol=1e-12,
                                       atol=1e-13)


def test_tree_kinematics_match_drake(lift):
    """TreeKinematics (numpy, many states at once) against Drake's body
    poses and spatial velocities, every body, at arbitrary states."""
    _, context = plant_context(lift)
    plant = lift.plant
    rng = np.random.default_rng(11)
    states = rng.normal(size=(4, 18)) * 0.3
    R, p, w, v = lift.kinematics.calc(states)
    for k, x in enumerate(states):
        plant.SetPositionsAndVelocities(context, x)
        for index in range(plant.num_bodies()):
            body = plant.get_body(BodyIndex(index))
            X = plant.EvalBodyPoseInWorld(context, body)
            V = plant.EvalBodySpatialVelocityInWorld(context, body)
            # Round-off of a chain of at most four joints.
            np.testing.assert_allclose(R[k, index], X.rotation().matrix(),
                                       atol=1e-14)
            np.testing.assert_allclose(p[k, index], X.translation(),
                                       atol=1e-14)
            np.testing.assert_allclose(w[k, index], V.rotational(),
                                       atol=1e-13)
            np.testing.assert_allclose(v[k, index], V.translational(),
                                       atol=1e-13)


def test_symbolic_laws_equal_the_leaf_systems():
    """On the SAP plant (a diagram without continuous state) the cylinder's
    state and drive and the guides' friction are C++ SymbolicVectorSystems
    of the same laws as the LeafSystems used elsewhere: at arbitrary plant
    states they give the same outputs to round-off (1e-12 relative: the
    same operations, Drake's libm against numpy's)."""
    from pydrake.systems.framework import DiagramBuilder

    from lift_drake.models.plant import (CylinderDrive, CylinderState,
                                         GuideFriction,
                                         symbolic_cylinder_drive,
                                         symbolic_cylinder_state,
                                         symbolic_guide_friction)
    from lift_drake.scalars import stateless_laws
    from lift_drake.scenario import load_scenario

    params = load_scenario("N3_cylinder").lift
    params.friction.coulomb = 150.0
    lift = AddLiftPlant(DiagramBuilder(), params)
    n = lift.plant.num_multibody_states()
    rng = np.random.default_rng(3)
    with stateless_laws(1e-3):
        pairs = [(CylinderState(lift), symbolic_cylinder_state(lift), 0),
                 (CylinderDrive(lift), symbolic_cylinder_drive(lift), 1),
                 (GuideFriction(lift.plant, params.friction),
                  symbolic_guide_friction(lift.plant, params.friction), 0)]
    for leaf, symbolic, force_inputs in pairs:
        assert symbolic.num_continuous_states() == 0
        leaf_context = leaf.CreateDefaultContext()
        symbolic_context = symbolic.CreateDefaultContext()
        for _ in range(5):
            x = rng.normal(scale=0.3, size=n)
            force = rng.normal(scale=1e5, size=force_inputs)
            for system, context in ((leaf, leaf_context),
                                    (symbolic, symbolic_context)):
                if force_inputs:
                    system.GetInputPort("control_force").FixValue(context,
                                                                  force)
                    system.GetInputPort("plant_state").FixValue(context, x)
                else:
                    system.get_input_port().FixValue(context, x)
            expected = leaf.get_output_port().Eval(leaf_context)
            value = symbolic.get_output_port().Eval(symbolic_context)
            assert np.any(expected != 0)
            np.testing.assert_allclose(value, expected, rtol=1e-12,
                                       atol=1e-12 * np.abs(expected).max())
