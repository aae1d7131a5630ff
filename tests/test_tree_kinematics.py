"""The points' Jacobians and bias accelerations from the joints' axes
(lift_drake.tree_kinematics) against Drake's own per-body calls."""

import numpy as np
import pytest
from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable

from lift_drake import linkages
from lift_drake.models.continuous_plant import (ClosedChain,
                                                ContinuousPlantLiftModel)
from lift_drake.scenario import load_scenario
from lift_drake.tree_kinematics import PointKinematics, supports

CHAINS = {
    "A02 N = 5": lambda: ClosedChain(linkages.n_four_bar_sdf(5)),
    "A03 Andrews": lambda: ClosedChain(linkages.andrews_squeezer_sdf()),
    "A04 Bricard": lambda: ClosedChain(linkages.bricard_sdf()),
    # The lift: revolute, prismatic (the roller, the cylinder) and welds.
    "N3_cylinder": lambda: ContinuousPlantLiftModel(
        load_scenario("N3_cylinder").lift).chain,
}


@pytest.mark.parametrize("name", CHAINS)
def test_points_kinematics_is_drakes(name):
    chain = CHAINS[name]()
    plant = chain.plant
    assert supports(plant)
    bodies = [chain._group_bodies[g] for g in chain._point_group]
    kinematics = PointKinematics(plant, bodies, chain._point_offsets)
    context = plant.CreateDefaultContext()
    world, kV = plant.world_frame(), JacobianWrtVariable.kV
    rng = np.random.default_rng(7)
    for _ in range(3):
        # Any state, on the closures or not: the relations are kinematic.
        plant.SetPositions(context, chain.default_positions
                           + rng.normal(0.0, 0.3, chain.n_q))
        plant.SetVelocities(context, rng.normal(0.0, 2.0, chain.n_v))
        J, bias = kinematics(context)
        for p, (body, offset) in enumerate(zip(bodies, chain._point_offsets)):
            frame = plant.get_body(BodyIndex(body)).body_frame()
            point = offset.reshape(3, 1)
            rows = slice(3 * p, 3 * p + 3)
            # Both are the same rigid-body relations evaluated in another
            # order: round-off of metre-sized links, speeds of a few
            # rad/s and m/s (accelerations ~10 m/s^2): 1e-12.
            np.testing.assert_allclose(
                J[rows], plant.CalcJacobianTranslationalVelocity(
                    context, kV, frame, point, world, world),
                rtol=0, atol=1e-12)
            np.testing.assert_allclose(
                bias[rows], plant.CalcBiasTranslationalAcceleration(
                    context, kV, frame, point, world, world)[:, 0],
                rtol=0, atol=1e-12)
        J_only, none = kinematics(context, with_bias=False)
        assert none is None and np.array_equal(J_only, J)


def test_other_joints_are_refused():
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import SpatialInertia, UniversalJoint

    plant = MultibodyPlant(0.0)
    body = plant.AddRigidBody("b", SpatialInertia.SolidCubeWithDensity(
        1000.0, 0.1))
    plant.AddJoint(UniversalJoint("u", plant.world_frame(), body.body_frame(),
                                  0.0))
    plant.Finalize()
    assert not supports(plant)
    with pytest.raises(ValueError, match="revolute, prismatic and weld"):
        PointKinematics(plant, [body.index()], [[0, 0, 0]])
