"""Translational Jacobians and bias accelerations of points fixed on the
bodies of a tree of revolute and prismatic joints, from the joints' axes,
at a cost linear in the bodies.

Drake's ``CalcJacobianTranslationalVelocity`` and
``CalcBiasTranslationalAcceleration`` answer for one body at a time, each
call walking the tree and filling a row of every speed: a mechanism with B
bodies carrying points pays B such calls, a cost that grows as B^2 (the
IFToMM N four-bar, ``lift_drake.linkages``: 80 bodies with points, 81
speeds). Here the bodies' poses come from the plant's pose output and their
bias spatial accelerations from one pass (``CalcSpatialAccelerationsFromVdot``
at v' = 0), both computed once for all bodies, and the rest from the
rigid-body relations (Featherstone, Rigid Body Dynamics Algorithms, 2008,
Sections 2.8 and 4.4): a speed v_k of a joint with the world axis a_k
through the point o_k (revolute) moves a point P of every body outboard of
it at

    revolute:  a_k x (p_P - o_k),        prismatic:  a_k,

the columns of P's Jacobian J_P; and P's bias acceleration is its body's
(origin Bo, angular velocity w, bias angular acceleration alpha_b,
translational a_b) carried to P by r = p_P - p_Bo:

    a_P,bias = a_b + alpha_b x r + w x (w x r),  w = sum_k a_k v_k (revolute).

Only revolute, prismatic and weld joints (``supports``); the callers keep
Drake's per-body calls for the others.
"""

import numpy as np
from pydrake.multibody.tree import JointIndex

from lift_drake.rotations import cross_rows

SUPPORTED_JOINTS = ("revolute", "prismatic", "weld")


def supports(plant) -> bool:
    """Whether every joint of ``plant`` is revolute, prismatic or weld."""
    return all(plant.get_joint(index).type_name() in SUPPORTED_JOINTS
               for index in plant.GetJointIndices())


def moved_bodies(plant) -> np.ndarray:
    """(speeds, bodies) bool: whether speed i moves body b (b outboard of
    i's joint)."""
    moves = np.zeros((plant.num_velocities(), plant.num_bodies()), bool)
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities():
            start = joint.velocity_start()
            moves[start:start + joint.num_velocities(), [
                int(b) for b in plant.GetBodiesKinematicallyAffectedBy(
                    [JointIndex(int(index))])]] = True
    return moves


class PointKinematics:
    """The points ``offsets[p]`` (m, in the frame of body ``bodies[p]``) of
    a finalized MultibodyPlant of floats whose joints all pass
    ``supports``: their stacked translational Jacobian (3 rows a point, in
    the order given) and bias accelerations, in the world frame, at the
    state of a context (see the module docstring)."""

    def __init__(self, plant, bodies, offsets):
        if not supports(plant):
            raise ValueError("PointKinematics needs revolute, prismatic and "
                             "weld joints only")
        self.plant = plant
        bodies = [int(b) for b in bodies]
        self._offsets = np.array(offsets, float).reshape(-1, 3)
        joints = [plant.get_joint(index) for index in plant.GetJointIndices()
                  if plant.get_joint(index).num_velocities()]
        self._speed = np.array([j.velocity_start() for j in joints], int)
        self._revolute = np.array([j.type_name() == "revolute"
                                   for j in joints], bool)
        # Each joint's axis and origin in its child body's frame C.
        axes, origins = [], []
        for joint in joints:
            X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
            axis = (joint.revolute_axis() if joint.type_name() == "revolute"
                    else joint.translation_axis())
            axes.append(X_CM.rotation().matrix() @ axis)
            origins.append(X_CM.translation())
        self._axes = np.array(axes).reshape(-1, 3)
        self._origins = np.array(origins).reshape(-1, 3)
        children = [int(j.child_body().index()) for j in joints]
        self._needed = sorted(set(bodies) | set(children))
        slot = {b: k for k, b in enumerate(self._needed)}
        self._point_slot = np.array([slot[b] for b in bodies], int)
        self._child_slot = np.array([slot[b] for b in children], int)
        self._point_bodies = bodies
        # The (point, joint) pairs where the joint moves the point's body.
        moves = moved_bodies(plant)[self._speed][:, bodies]
        self._pair_joint, self._pair_point = np.nonzero(moves)
        self._pair_revolute = self._revolute[self._pair_joint]
        # w at each point = spin @ (a_k v_k): the revolute joints moving it.
        self._spin = (moves & self._revolute[:, None]).T.astype(float)
        self.n_v = plant.num_velocities()

    def __call__(self, context, with_bias: bool = True):
        """(J, bias): J (3 P, n_v) the points' stacked translational
        Jacobians, bias (3 P) their bias accelerations (J v)' - J v', or
        None without ``with_bias``, at the state in ``context``."""
        plant = self.plant
        poses = plant.get_body_poses_output_port().Eval(context)
        X = np.array([poses[b].GetAsMatrix34() for b in self._needed])
        R, p = X[:, :, :3], X[:, :, 3]
        R_child = R[self._child_slot]
        a = (R_child @ self._axes[:, :, None])[:, :, 0]
        o = p[self._child_slot] + (R_child @ self._origins[:, :, None])[
            :, :, 0]
        r = (R[self._point_slot] @ self._offsets[:, :, None])[:, :, 0]
        points = p[self._point_slot] + r
        k, i = self._pair_joint, self._pair_point
        columns = a[k].copy()
        rev = self._pair_revolute
        columns[rev] = cross_rows(a[k[rev]], points[i[rev]] - o[k[rev]])
        J = np.zeros((len(r), 3, self.n_v))
        J[i, :, self._speed[k]] = columns
        J = J.reshape(-1, self.n_v)
        if not with_bias:
            return J, None
        v = plant.GetVelocities(context)
        w = self._spin @ (a * v[self._speed][:, None])
        accelerations = plant.CalcSpatialAccelerationsFromVdot(
            context, np.zeros(self.n_v))
        A = np.array([accelerations[b].get_coeffs()
                      for b in self._point_bodies]).reshape(-1, 6)
        bias = (A[:, 3:] + cross_rows(A[:, :3], r)
                + w * (w * r).sum(axis=1)[:, None]
                - r * (w * w).sum(axis=1)[:, None])
        return J, bias.ravel()
