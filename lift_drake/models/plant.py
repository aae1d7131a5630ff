"""The 3D lift as a Drake MultibodyPlant loaded from SDF (Sections 3 and 5).

``AddLiftPlant`` parses the SDF of ``lift_drake.sdf_model`` into a discrete
``MultibodyPlant`` with the SAP solver, which enforces the five
``drake:ball_constraint`` loop closures (compliantly: their violation shrinks
with the time step). ``LiftPlant`` holds the plant and reads the paper's
quantities theta, theta', h, h', s, s' off its state, one context at a time
or, vectorized, for many states at once (``TreeKinematics``).

``PlantLiftModel`` is the model of the contract (``lift_drake.models``): one
Diagram holding the plant, its SceneGraph, the systems that compute its
outputs and, when asked, its meshcat visualization. Ports: input
``control_force``; outputs ``lift_state``, ``actuator_state``,
``constraint_violation`` (the largest closure gap, m), ``platform_tilt``
(the largest of |roll|, |pitch|, rad) and ``state`` (the plant's [q; v]).
The load's mass is a parameter of the plant's context.

The plant's joint coordinates are displacements from Table 4's configuration:
every pivot angle is theta - theta_0 and every slider position s - s_0.
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.lcm import DrakeLcm
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (AddMultibodyPlant, MultibodyPlant,
                                     MultibodyPlantConfig)
from pydrake.common.value import AbstractValue
from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable, \
    MultibodyForces, PrismaticJoint
from pydrake.systems.framework import BasicVector, Diagram, DiagramBuilder, \
    LeafSystem, ValueProducer
from pydrake.symbolic import (Expression, Variable, cos as sym_cos,
                              sin as sym_sin)
from pydrake.systems.primitives import AffineSystem, MatrixGain, Multiplexer
from pydrake.visualization import ApplyVisualizationConfig, \
    VisualizationConfig

from lift_drake.errors import UserError
from lift_drake.mechanism import lift_mechanism
from lift_drake.models import LiftModel
from lift_drake.parameters import LiftParameters, check_height
from lift_drake.rotations import cross_rows, rotation_from_euler, skew
from lift_drake.scalars import laws_are_stateless, symbolic_function
from lift_drake.sdf_model import (DECK, GROUND, LOAD, MODEL_NAME,
                                  MOUNT_JOINTS, PLATFORM, actuated_joints,
                                  ball_constraints, lift_sdf_text,
                                  mount_damping, mount_inertias, tree_joints)

THETA_JOINT = "pivot_O"
"""The tree joint whose angle is theta - theta_0 (bar 1 on the ground)."""
ROLLER_JOINT = "slider_A"
"""The tree joint whose position is s - s_0 (the front bottom roller)."""


def default_plant_config() -> MultibodyPlantConfig:
    """SAP, 1 ms (Table 7's output step): constraints need a discrete plant
    with the SAP solver. Output ports unsampled: the lift reads only the
    state port, whose value is the same either way, and skipping the
    sampled copies saves about 10 % per step."""
    return MultibodyPlantConfig(time_step=1e-3,
                                discrete_contact_approximation="sap",
                                use_sampled_output_ports=False)


class PlantConfigError(UserError):
    """A MultibodyPlantConfig the lift cannot use."""


def check_plant_config(config: MultibodyPlantConfig) -> None:
    """Raises PlantConfigError unless ``config`` is discrete SAP."""
    if not (math.isfinite(config.time_step) and config.time_step > 0):
        raise PlantConfigError(
            f"plant.time_step = {config.time_step!r} is invalid: the loop "
            "closures need a discrete plant, time_step > 0 (e.g. 1e-3 s)")
    if config.discrete_contact_approximation != "sap":
        raise PlantConfigError(
            "plant.discrete_contact_approximation = "
            f"{config.discrete_contact_approximation!r} is invalid: the "
            "ball-constraint loop closures need 'sap'")


MOUNT_STABILITY = 2.0
"""The largest omega dt of the compliant load mount's fastest mode that
the SAP plant runs: the stability limit of its explicit spring step
(measured on B1, 2000 kg 0.3 m off centre, 1 ms: omega dt = 1.76, 1.93 and
2.00 settle to the static tilt, 2.78 diverges within 6 ms)."""


def stable_time_step(scenario) -> float:
    """The longest plant time step at which the loop stays stable: the
    controller acts on the state sampled at each step, like an explicit
    Euler step of the loop linearized at theta_e (eqs. 68-71), whose
    stability limit is 2 / |fastest pole|. Beyond it the closures open by
    decimetres or SAP's solve fails."""
    return 2.0 / float(np.max(np.abs(scenario.loop_poles())))


def _roll_pitch(R) -> np.ndarray:
    """(roll, pitch) of platform rotation matrices R (..., 3, 3) relative
    to level; Table 4: the platform's local x is global X, its local y
    global Z."""
    x_axis, y_axis = R[..., :, 0], R[..., :, 1]
    return np.stack([np.arctan2(-y_axis[..., 1], y_axis[..., 2]),
                     np.arctan2(x_axis[..., 2], x_axis[..., 0])], axis=-1)


def _quaternion_matrices(quaternion: np.ndarray) -> np.ndarray:
    """Rotations (N, 3, 3) of quaternions (N, 4) [w, x, y, z], normalized
    first (as Drake's QuaternionFloatingJoint reads its q)."""
    w, x, y, z = (quaternion / np.linalg.norm(
        quaternion, axis=1, keepdims=True)).T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z),
                  2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z),
                  2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x),
                  1 - 2 * (x * x + y * y)], axis=-1)], axis=1)


class TreeKinematics:
    """World poses and velocities of every body of a finalized
    MultibodyPlant whose joints are revolute, prismatic, welds or
    quaternion floating joints (a chassis on its wheels), for many states
    at once (numpy): what the plant's output ports compute one state at a
    time, without a Python call per state."""

    def __init__(self, plant: MultibodyPlant):
        self.plant = plant
        self.n_q = plant.num_positions()
        joints = {}
        for index in plant.GetJointIndices():
            joint = plant.get_joint(index)
            kind = joint.type_name()
            if kind not in ("revolute", "prismatic", "weld",
                            "quaternion_floating"):
                raise UserError(
                    f"joint {joint.name()!r} is of type {kind!r}: the "
                    "batched kinematics handle revolute, prismatic, weld "
                    "and quaternion floating joints only")
            joints[int(joint.child_body().index())] = joint
        self._steps = []
        done = {int(plant.world_body().index())}

        def add(body_index):
            if body_index in done:
                return
            joint = joints[body_index]
            parent = int(joint.parent_body().index())
            add(parent)
            X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
            X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
            X_MC = X_CM.inverse()
            kind = joint.type_name()
            if kind == "revolute":
                axis = joint.revolute_axis()
            elif kind == "prismatic":
                axis = joint.translation_axis()
            else:
                axis = None
            X_FM = joint.X_FM() if kind == "weld" else None
            K = skew(axis) if kind == "revolute" else None
            self._steps.append((
                body_index, parent, kind,
                X_PF.rotation().matrix(), X_PF.translation(),
                X_MC.rotation().matrix(), X_MC.translation(), axis,
                None if X_FM is None else X_FM.rotation().matrix(),
                None if X_FM is None else X_FM.translation(),
                joint.position_start() if kind != "weld" else -1,
                joint.velocity_start() if kind != "weld" else -1,
                # Rodrigues' K and K^2 of a revolute joint's axis.
                None if K is None else (K, K @ K)))
            done.add(body_index)

        for body_index in sorted(joints):
            add(body_index)
        self.num_bodies = plant.num_bodies()

    def calc(self, states: np.ndarray):
        """(R_WB, p_WB, w_WB, v_WB) of every body, shapes (N, nb, 3, 3),
        (N, nb, 3) x 3, for plant states (N, n_q + n_v) as rows."""
        states = np.atleast_2d(states)
        n = len(states)
        q, v = states[:, :self.n_q], states[:, self.n_q:]
        zero = np.zeros((n, 3))
        R, p = {0: np.broadcast_to(np.eye(3), (n, 3, 3))}, {0: zero}
        w, vel = {0: zero}, {0: zero}
        for (child, parent, kind, R_PF, p_PF, R_MC, p_MC, axis, R_FM_weld,
             p_FM_weld, iq, iv, rodrigues) in self._steps:
            R_WP, p_WP = R[parent], p[parent]
            R_WF = _times(R_WP, R_PF)
            p_WF = p_WP + _applied(R_WP, p_PF)
            if kind == "revolute":
                # R_WF (I + s K + (1 - c) K^2), Rodrigues' formula with
                # the axis's K: two products with constants.
                K, K2 = rodrigues
                angle = q[:, iq, None, None]
                R_WM = (R_WF + np.sin(angle) * _times(R_WF, K)
                        + (1 - np.cos(angle)) * _times(R_WF, K2))
                p_WM = p_WF
            elif kind == "prismatic":
                R_WM = R_WF
                p_WM = p_WF + _applied(R_WF, axis) * q[:, iq, None]
            elif kind == "quaternion_floating":
                R_WM = R_WF @ _quaternion_matrices(q[:, iq:iq + 4])
                p_WM = p_WF + np.einsum("nij,nj->ni", R_WF,
                                        q[:, iq + 4:iq + 7])
            else:
                R_WM = _times(R_WF, R_FM_weld)
                p_WM = p_WF + _applied(R_WF, p_FM_weld)
            R[child] = _times(R_WM, R_MC)
            p[child] = p_WM + _applied(R_WM, p_MC)
            w_C, v_C = w[parent], vel[parent] + cross_rows(
                w[parent], p[child] - p_WP)
            if kind == "revolute":
                w_rel = _applied(R_WF, axis) * v[:, iv, None]
                w_C = w_C + w_rel
                v_C = v_C + cross_rows(w_rel, p[child] - p_WM)
            elif kind == "prismatic":
                v_C = v_C + _applied(R_WF, axis) * v[:, iv, None]
            elif kind == "quaternion_floating":
                # v = [w_FM; v_FM], both expressed in F.
                w_rel = np.einsum("nij,nj->ni", R_WF, v[:, iv:iv + 3])
                w_C = w_C + w_rel
                v_C = v_C + np.einsum("nij,nj->ni", R_WF,
                                      v[:, iv + 3:iv + 6]) \
                    + cross_rows(w_rel, p[child] - p_WM)
            w[child], vel[child] = w_C, v_C
        bodies = range(self.num_bodies)
        return tuple(np.stack([part.get(b, 0.0 * part[0]) for b in bodies],
                              axis=1) for part in (R, p, w, vel))


def _times(R: np.ndarray, M: np.ndarray) -> np.ndarray:
    """R @ M for rotations R (N, 3, 3) and a constant M (3, 3), as one
    (3N, 3) x (3, 3) product (BLAS: a tenth of numpy's stacked matmul's
    instructions)."""
    return (np.ascontiguousarray(R).reshape(-1, 3) @ M).reshape(R.shape)


def _applied(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """R @ x for rotations R (N, 3, 3) and a constant vector x (3,)."""
    return (np.ascontiguousarray(R).reshape(-1, 3) @ x).reshape(R.shape[:-1])


@dataclass
class LiftPlant:
    """A lift MultibodyPlant and the helpers that read the paper's
    quantities off it. Built by ``AddLiftPlant``."""

    plant: MultibodyPlant
    scene_graph: object
    params: LiftParameters
    stability: object = None
    """The ``StabilityConfig`` whose chassis the lift stands on
    (``lift_drake.chassis``), or None: the base welded to the world."""

    def __post_init__(self):
        # Handles looked up once: the measurements run at every sample.
        plant = self.plant
        self._platform = plant.GetBodyByName(PLATFORM)
        rigid = self.params.load.is_rigid
        self.mount = [] if rigid else [plant.GetJointByName(name)
                                       for name in MOUNT_JOINTS]
        """The compliant mount's joints (roll, pitch); [] if welded."""
        self._deck = (self._platform if rigid
                      else plant.GetBodyByName(DECK))
        """Whose tilt is the platform's: the deck's on a compliant mount
        (``sdf_model``)."""
        self._pivot = plant.GetJointByName(THETA_JOINT)
        self._slider = plant.GetJointByName(ROLLER_JOINT)
        self._cylinder = self.params.actuator.type == "cylinder"
        self._balls = [
            (plant.GetBodyByName(name_A), np.array(p_AP, float),
             plant.GetBodyByName(name_B), np.array(p_BQ, float))
            for name_A, p_AP, name_B, p_BQ in ball_constraints(self.params)]
        self._ball_A = np.array([int(b.index()) for b, *_ in self._balls])
        self._ball_B = np.array([int(b.index()) for _, _, b, _ in
                                 self._balls])
        self._ball_p_AP = np.array([p for _, p, _, _ in self._balls])
        self._ball_p_BQ = np.array([p for *_, p in self._balls])
        self.kinematics = TreeKinematics(plant)
        self._bodies = [plant.get_body(BodyIndex(i))
                        for i in range(plant.num_bodies())]
        self._scratch = plant.CreateDefaultContext()
        """A context ``outputs_of_state`` sets, whole, at each call."""
        # The joints' zero: the mechanism posed at the built h_0 (Table 4),
        # posed once, not at every rest state.
        self._zero_poses = _body_poses(lift_mechanism(
            self.params, self.params.physical.initial_height))
        self._tree_joints = [(plant.GetJointByName(name), table6, side)
                             for name, table6, side, _ in
                             tree_joints(self.params.stages)]
        self.chassis = None
        """``chassis.ChassisOutputs`` of a lift on wheels, or None."""
        if self.stability is not None:
            from lift_drake.chassis import ChassisOutputs

            self._ground = plant.GetBodyByName(GROUND)
            self.chassis = ChassisOutputs(plant, self.stability,
                                          self._ground)
            self._load_index = int(plant.GetBodyByName(LOAD).index())
            from lift_drake.chassis import pothole_joints

            self.potholes = pothole_joints(plant, self.stability)
            """(joint, feature) of the potholes, locked until their
            time."""

    def joint(self, name: str):
        return self.plant.GetJointByName(name)

    def state_index(self, joint_name: str) -> tuple[int, int]:
        """(position index, velocity index) of a 1-DOF joint in the plant's
        state vector x = [q; v]."""
        joint = self.joint(joint_name)
        return (joint.position_start(),
                self.plant.num_positions() + joint.velocity_start())

    # --- configurations ---------------------------------------------------

    def consistent_positions(self, height: float) -> np.ndarray:
        """Joint positions q with the platform at ``height`` and every loop
        closed: each tree joint's displacement between the mechanism posed
        at h_0 (Table 4, the joints' zero) and posed at ``height``
        (``lift_mechanism(params, height)``, eqs. 17-21)."""
        check_height("height", height, self.params.top_height)
        poses = [self._zero_poses,
                 _body_poses(lift_mechanism(self.params, height))]
        q = np.zeros(self.plant.num_positions())
        for joint, _, _ in self._tree_joints:
            child, parent = joint.child_body().name(), \
                joint.parent_body().name()
            (R_P0, p_P0), (R_C0, p_C0) = poses[0][parent], poses[0][child]
            (R_P, p_P), (R_C, p_C) = poses[1][parent], poses[1][child]
            X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
            if joint.type_name() == "revolute":
                # The child's rotation relative to the parent, about the
                # joint axis (expressed in the parent at Table 4's pose).
                delta = (R_P.T @ R_C) @ (R_P0.T @ R_C0).T
                axis = (joint.frame_on_parent().GetFixedPoseInBodyFrame()
                        .rotation().matrix() @ joint.revolute_axis())
                sin_part = 0.5 * np.array([delta[2, 1] - delta[1, 2],
                                           delta[0, 2] - delta[2, 0],
                                           delta[1, 0] - delta[0, 1]])
                q[joint.position_start()] = math.atan2(
                    axis @ sin_part, 0.5 * (np.trace(delta) - 1))
            else:
                point = X_CM.translation()
                rel0 = R_P0.T @ (p_C0 + R_C0 @ point - p_P0)
                rel = R_P.T @ (p_C + R_C @ point - p_P)
                axis = (joint.frame_on_parent().GetFixedPoseInBodyFrame()
                        .rotation().matrix() @ joint.translation_axis())
                q[joint.position_start()] = axis @ (rel - rel0)
        if self.chassis is not None:
            start = self._ground.floating_positions_start()
            q[start:start + 7] = self.undeflected_pose()
        return q

    def horizontal_loads(self, height: float) -> list:
        """The wind and the manual force on the lift on wheels at
        ``height`` (``stability.horizontal_loads`` toward
        ``wind_direction``)."""
        from lift_drake.stability import horizontal_loads

        config = self.stability
        return horizontal_loads(config, self.params, height,
                                math.radians(config.wind_direction))

    def undeflected_pose(self) -> np.ndarray:
        """The chassis's floating q [quaternion w x y z; position] with
        its wheels touching the sloped ground, tyres undeflected."""
        from pydrake.math import RotationMatrix

        from lift_drake.stability import ground_rotation

        R = ground_rotation(self.stability)
        deck = [0.0, 0.0, self.stability.chassis.deck_height]
        return np.concatenate([RotationMatrix(R).ToQuaternion().wxyz(),
                               R @ deck])

    def set_height(self, plant_context, height: float) -> None:
        """Puts the plant at rest at platform ``height``, all constraints
        satisfied (h must lie in (0, N L)), a compliant load mount at its
        static tilt (``settle_mount``)."""
        plant = self.plant
        plant.SetPositions(plant_context, self.consistent_positions(height))
        plant.SetVelocities(plant_context, np.zeros(plant.num_velocities()))
        self.settle_mount(plant, plant_context)
        if self.chassis is not None:
            from lift_drake.chassis import rest_pose

            machine = [plant.GetModelInstanceByName(MODEL_NAME)]
            X_WG = plant.EvalBodyPoseInWorld(plant_context, self._ground)
            cog = X_WG.inverse() @ plant.CalcCenterOfMassPositionInWorld(
                plant_context, machine)
            weight = plant.CalcTotalMass(plant_context, machine) \
                * self.params.g
            q = plant.GetPositions(plant_context)
            start = self._ground.floating_positions_start()
            q[start:start + 7] = rest_pose(self.stability, weight, cog,
                                           self.horizontal_loads(height))
            plant.SetPositions(plant_context, q)
            self.settle_mount(plant, plant_context)
            for joint, _ in self.potholes:
                joint.Lock(plant_context)

    def settle_mount(self, plant, plant_context) -> None:
        """``settle_mount`` of this lift's mount, if it has one, in the
        context of ``plant`` (this lift's or one parsed from its SDF)."""
        settle_mount(plant, plant_context,
                     [plant.GetJointByName(j.name()) for j in self.mount],
                     self.params.load.tilt_stiffness)

    # --- measurements, one context ----------------------------------------

    def lift_state(self, plant_context) -> np.ndarray:
        """[theta, theta', h, h', s, s'] of the plant: theta from the front
        left bar's pivot O, s from the actuated roller's slider, h and h'
        from the platform centroid's world pose and velocity."""
        plant, params = self.plant, self.params
        if self.chassis is not None:
            # Relative to the chassis: the batched kinematics.
            return self.outputs_of_state(plant.GetPositionsAndVelocities(
                plant_context))["lift_state"][0]
        q = plant.GetPositions(plant_context)
        v = plant.GetVelocities(plant_context)
        pivot, slider = self._pivot, self._slider
        pose = plant.EvalBodyPoseInWorld(plant_context, self._platform)
        velocity = plant.EvalBodySpatialVelocityInWorld(plant_context,
                                                        self._platform)
        return np.array([
            params.theta_0 + q[pivot.position_start()],
            v[pivot.velocity_start()],
            pose.translation()[2], velocity.translational()[2],
            params.s_0 + q[slider.position_start()],
            v[slider.velocity_start()]])

    def platform_tilt(self, plant_context) -> np.ndarray:
        """(roll, pitch) of the platform relative to level (rad): with ideal
        joints it stays level, up to the constraints' compliance; on a
        compliant load mount its deck tilts. On a chassis: relative to the
        chassis."""
        R = self.plant.EvalBodyPoseInWorld(
            plant_context, self._deck).rotation().matrix()
        if self.chassis is not None:
            R = self.plant.EvalBodyPoseInWorld(
                plant_context, self._ground).rotation().matrix().T @ R
        return _roll_pitch(R)

    def constraint_violations(self, plant_context) -> np.ndarray:
        """|p_WP - p_WQ| (m) for each ball constraint (E, B, E', B', D')."""
        x = self.plant.GetPositionsAndVelocities(plant_context)
        return self.outputs_of_state(x)["closure_gaps"][0]

    def constraint_jacobian(self, plant_context) -> np.ndarray:
        """d(p_WP - p_WQ)/dq of all ball constraints, stacked (3 rows each).
        Every joint here has q' = v, so the velocity Jacobian is the
        position Jacobian."""
        plant = self.plant
        world = plant.world_frame()
        rows = []
        for body_A, p_AP, body_B, p_BQ in self._balls:
            J_P = plant.CalcJacobianTranslationalVelocity(
                plant_context, JacobianWrtVariable.kQDot,
                body_A.body_frame(), p_AP, world, world)
            J_Q = plant.CalcJacobianTranslationalVelocity(
                plant_context, JacobianWrtVariable.kQDot,
                body_B.body_frame(), p_BQ, world, world)
            rows.append(J_P - J_Q)
        return np.vstack(rows)

    # --- measurements, many states ----------------------------------------

    def outputs_from_states(self, states: np.ndarray) -> dict:
        """For plant states x = [q; v] as rows: ``lift_state`` (N, 6),
        ``actuator_state`` (N, 2) (the roller's [s, s'] from its slider, the
        cylinder's [l, l'] from theta), ``closure_gaps`` (N, n_closures) of
        the ball constraints,
        ``constraint_violation`` (N, 1) their largest and ``platform_tilt``
        (N, 1), the largest of |roll| and |pitch|; vectorized."""
        states = np.atleast_2d(states)
        return self._outputs(states, *self.kinematics.calc(states))

    def outputs_of_state(self, x: np.ndarray) -> dict:
        """``outputs_from_states`` of the one state x, its bodies' poses and
        velocities from the plant's own kinematics (C++: for one state the
        batched numpy costs 2.9 ms on N3's 20 bodies, this 0.5 ms)."""
        plant, context = self.plant, self._scratch
        plant.SetPositionsAndVelocities(context, x)
        n = len(self._bodies)
        R = np.empty((1, n, 3, 3))
        p, w, vel = (np.empty((1, n, 3)) for _ in range(3))
        for i, body in enumerate(self._bodies):
            pose = plant.EvalBodyPoseInWorld(context, body)
            velocity = plant.EvalBodySpatialVelocityInWorld(context, body)
            R[0, i], p[0, i] = pose.rotation().matrix(), pose.translation()
            w[0, i], vel[0, i] = (velocity.rotational(),
                                  velocity.translational())
        return self._outputs(x[None], R, p, w, vel)

    def _outputs(self, states, R, p, w, vel) -> dict:
        """``outputs_from_states`` from the bodies' world poses and
        velocities at ``states``."""
        chassis = {}
        if self.chassis is not None:
            chassis = self.chassis.calc(R, p, w, vel)
            R, p, vel = _relative_to(int(self._ground.index()), R, p, w, vel)
        params, n_q = self.params, self.plant.num_positions()
        k = int(self._platform.index())
        i_theta, i_s = self._pivot.position_start(), \
            self._slider.position_start()
        lift_state = np.column_stack([
            params.theta_0 + states[:, i_theta],
            states[:, n_q + self._pivot.velocity_start()],
            p[:, k, 2], vel[:, k, 2],
            params.s_0 + states[:, i_s],
            states[:, n_q + self._slider.velocity_start()]])
        p_WP = np.einsum("nbij,bj->nbi", R[:, self._ball_A],
                         self._ball_p_AP) + p[:, self._ball_A]
        p_WQ = np.einsum("nbij,bj->nbi", R[:, self._ball_B],
                         self._ball_p_BQ) + p[:, self._ball_B]
        gaps = np.linalg.norm(p_WP - p_WQ, axis=2)
        tilt = np.abs(_roll_pitch(R[:, int(self._deck.index())])).max(
            axis=1)
        if self._cylinder:
            actuator = params.actuator_state(lift_state[:, 0],
                                             lift_state[:, 1])
        else:
            actuator = lift_state[:, 4:6]
        return {"lift_state": lift_state, "actuator_state": actuator,
                "closure_gaps": gaps,
                "constraint_violation": gaps.max(axis=1)[:, None],
                "platform_tilt": tilt[:, None], **chassis}

    def output_sizes(self) -> dict:
        """name -> width of the outputs of ``PlantOutputs``: the lift's and,
        on a chassis, its (``ChassisOutputs.columns``)."""
        sizes = dict(PlantOutputs.NAMES)
        if self.chassis is not None:
            sizes.update((name, len(columns)) for name, columns
                         in self.chassis.columns.items())
        return sizes

    def set_load_mass(self, plant_context, mass: float) -> None:
        """The load's mass in ``plant_context`` (and in the chassis's
        centre of gravity)."""
        self.plant.GetBodyByName(LOAD).SetMass(plant_context, mass)
        if self.chassis is not None:
            self.chassis.set_mass(self._load_index, mass)

    def position_names(self) -> tuple:
        """``q_<joint>`` for each coordinate of the plant's q, in order
        (``q_<joint>_<coordinate>`` for a joint of several: the chassis's
        ``q_ground_qw`` ... ``q_ground_z``)."""
        names = [""] * self.plant.num_positions()
        for index in self.plant.GetJointIndices():
            joint = self.plant.get_joint(index)
            for k in range(joint.num_positions()):
                names[joint.position_start() + k] = (
                    f"q_{joint.name()}" if joint.num_positions() == 1 else
                    f"q_{joint.name()}_{joint.position_suffix(k)}")
        return tuple(names)

    def actuator_state_system(self):
        """A system from the plant state x = [q; v] to the actuator's
        state: [s, s'] of the roller's slider (an AffineSystem), or
        [l(theta), l'] of the cylinder from pivot O (``CylinderState``)."""
        n = self.plant.num_multibody_states()
        if self._cylinder:
            if laws_are_stateless():
                return symbolic_cylinder_state(self)
            return CylinderState(self)
        i_q, i_v = self.state_index(ROLLER_JOINT)
        D = np.zeros((2, n))
        D[0, i_q] = 1.0
        D[1, i_v] = 1.0
        return AffineSystem(A=np.zeros((0, 0)), B=np.zeros((0, n)),
                            f0=np.zeros(0), C=np.zeros((2, 0)), D=D,
                            y0=[self.params.s_0, 0.0])

    def add_position_output(self, builder, state_port) -> object:
        """A MatrixGain selecting q from [q; v]: the ``plant_positions``
        output that replays a run on the plant's geometry exactly."""
        n_q = self.plant.num_positions()
        select = builder.AddNamedSystem("select_positions", MatrixGain(
            np.eye(n_q, self.plant.num_multibody_states())))
        builder.Connect(state_port, select.get_input_port())
        return select.get_output_port()


def _relative_to(k: int, R, p, w, v):
    """(R, p, v) of every body relative to body ``k`` (its frame: poses,
    and the velocities of the body points relative to it, in it) from the
    world's (``TreeKinematics.calc``)."""
    R_K, p_K, w_K, v_K = R[:, k], p[:, k], w[:, k], v[:, k]
    offset = p - p_K[:, None]
    relative = v - v_K[:, None] - np.cross(w_K[:, None], offset)
    return (np.einsum("nji,nbjk->nbik", R_K, R),
            np.einsum("nji,nbj->nbi", R_K, offset),
            np.einsum("nji,nbj->nbi", R_K, relative))


def _body_poses(mechanism) -> dict:
    """name -> (R_WB, p_WB) of the mechanism's bodies (and the ground)."""
    poses = {GROUND: (np.eye(3), np.zeros(3))}
    for body in mechanism.bodies:
        poses[body.name] = (rotation_from_euler(body.euler_xyz),
                            np.asarray(body.position, float))
    return poses


def settle_mount(plant, context, joints, stiffness: float) -> None:
    """Sets the compliant load mount's angles (``joints``, roll then pitch)
    in ``context`` to their static equilibrium with the plant's other
    positions as they are: the springs' -k_t phi balance the load's weight
    (its generalized gravity force), by Newton's method on the 2 x 2
    system, Jacobian by central differences (1e-7 rad). No joints: no
    mount."""
    if not joints:
        return
    iq = [j.position_start() for j in joints]
    iv = [j.velocity_start() for j in joints]
    q = plant.GetPositions(context)

    def residual(phi):
        q[iq] = phi
        plant.SetPositions(context, q)
        return plant.CalcGravityGeneralizedForces(context)[iv] \
            - stiffness * phi

    phi, step = np.zeros(2), 1e-7
    for _ in range(20):
        r = residual(phi)
        if np.abs(r).max() <= 1e-9 * stiffness * max(
                1e-6, np.abs(phi).max()):
            return
        J = np.column_stack([(residual(phi + step * e)
                              - residual(phi - step * e)) / (2 * step)
                             for e in np.eye(2)])
        phi = phi - np.linalg.solve(J, r)
    raise RuntimeError(f"the load mount found no rest angle: {phi} rad, "
                       f"residual {r} N m")


class PlantOutputsModel(LiftModel):
    """What the SAP and the continuous plant models share: their outputs,
    computed from the state of an SDF plant (``LiftPlant``) one state at a
    time by their ports and all samples at once by ``batch_outputs``.
    Both build the SDF's compliant load mount."""

    tilting_load = True
    extra_outputs = {"constraint_violation": ("constraint_violation",),
                     "platform_tilt": ("platform_tilt",)}
    batched_outputs = ("lift_state", "actuator_state",
                       "constraint_violation", "platform_tilt",
                       "plant_positions")

    def _export_outputs(self, builder, lift: LiftPlant, state_port,
                        actuation_port) -> None:
        """Exports the ports (``export_plant_outputs``) and records the
        plant's coordinates as an extra output (and, on a chassis, its
        outputs: ``lift_drake.chassis``)."""
        self.lift = lift
        self.extra_outputs = {**type(self).extra_outputs,
                              "plant_positions": lift.position_names()}
        if lift.chassis is not None:
            self.extra_outputs.update(lift.chassis.columns)
            self.batched_outputs = type(self).batched_outputs + tuple(
                lift.chassis.columns)
        export_plant_outputs(builder, lift, state_port, actuation_port)

    def batch_outputs(self, states: np.ndarray) -> dict:
        return plant_batch_outputs(self.lift, states)


def export_plant_outputs(builder, lift: LiftPlant, state_port,
                         actuation_port) -> None:
    """The plant models' ports on ``builder``: input ``control_force``
    (``actuation_port``, through a ``CylinderDrive`` for a cylinder);
    outputs ``lift_state``, ``actuator_state``, ``constraint_violation``,
    ``platform_tilt`` (``PlantOutputs``), ``plant_positions`` and
    ``state`` (``state_port``, the plant's [q; v])."""
    outputs = builder.AddNamedSystem("outputs", PlantOutputs(lift))
    # The controller reads the actuator's state at every step: its own
    # system, not the whole kinematics of PlantOutputs.
    actuator = builder.AddNamedSystem("actuator_state",
                                      lift.actuator_state_system())
    for system in (outputs, actuator):
        builder.Connect(state_port, system.get_input_port(0))
    builder.ExportOutput(actuator.get_output_port(), "actuator_state")
    if lift.params.actuator.type == "cylinder":
        drive = builder.AddNamedSystem(
            "cylinder_drive", symbolic_cylinder_drive(lift)
            if laws_are_stateless() else CylinderDrive(lift))
        builder.Connect(state_port, drive.GetInputPort("plant_state"))
        builder.Connect(drive.GetOutputPort("actuation"), actuation_port)
        actuation_port = drive.GetInputPort("control_force")
    builder.ExportInput(actuation_port, "control_force")
    for name in lift.output_sizes():
        builder.ExportOutput(outputs.GetOutputPort(name), name)
    builder.ExportOutput(lift.add_position_output(builder, state_port),
                         "plant_positions")
    builder.ExportOutput(state_port, "state")


def plant_batch_outputs(lift: LiftPlant, states: np.ndarray) -> dict:
    """The plant models' state-only outputs for plant states as rows."""
    outputs = lift.outputs_from_states(states)
    outputs["plant_positions"] = states[:, :lift.plant.num_positions()]
    return outputs


def AddLiftPlant(builder, params: LiftParameters,
                 plant_config: MultibodyPlantConfig | None = None,
                 stability=None) -> LiftPlant:
    """Adds the lift's MultibodyPlant (and a SceneGraph) to ``builder``,
    parsed from the SDF that ``lift_sdf_text(params)`` writes, finalized;
    given a ``StabilityConfig`` as ``stability``, standing on its chassis's
    wheels on its sloped ground (``lift_drake.chassis``).

    ``plant_config`` defaults to ``default_plant_config()`` (SAP, 1 ms);
    anything else than a discrete SAP plant raises PlantConfigError.
    """
    params.validate()
    config = plant_config or default_plant_config()
    check_plant_config(config)
    plant, scene_graph = AddMultibodyPlant(config, builder)
    Parser(plant).AddModelsFromString(lift_sdf_text(
        params, None if stability is None else stability.chassis), "sdf")
    if stability is not None:
        from lift_drake.chassis import add_ground

        add_ground(plant, stability)
    # Table 3's g (Drake's default is 9.81).
    plant.mutable_gravity_field().set_gravity_vector([0, 0, -params.g])
    plant.Finalize()
    lift = LiftPlant(plant, scene_graph, params, stability)
    default_q = lift.consistent_positions(params.physical.initial_height)
    for joint, _, _ in lift._tree_joints:
        joint.set_default_positions([default_q[joint.position_start()]])
    if stability is not None:
        start = lift._ground.floating_positions_start()
        plant.GetJointByName(GROUND).set_default_positions(
            default_q[start:start + 7])
    return lift


class PlantOutputs(LeafSystem):
    """Input ``plant_state`` x = [q; v]; outputs ``lift_state``,
    ``constraint_violation`` and ``platform_tilt``
    (``LiftPlant.outputs_of_state``, computed once for all of them in a
    cache entry: read through the ports by the health checks while a run
    goes on)."""

    NAMES = {"lift_state": 6, "constraint_violation": 1, "platform_tilt": 1}

    def __init__(self, lift: LiftPlant):
        super().__init__()
        self._lift = lift
        self._state = self.DeclareVectorInputPort(
            "plant_state", lift.plant.num_multibody_states())
        self._entry = self.DeclareCacheEntry(
            "outputs", ValueProducer(
                allocate=lambda: AbstractValue.Make({}),
                calc=self._calc_outputs),
            {self.all_input_ports_ticket()})
        for name, size in lift.output_sizes().items():
            self.DeclareVectorOutputPort(
                name, size, self._calc(name), {self._entry.ticket()})

    def _calc_outputs(self, context, value) -> None:
        value.set_value(self._lift.outputs_of_state(
            self._state.Eval(context)))

    def _calc(self, name):
        def calc(context, output: BasicVector):
            output.SetFromVector(self._entry.Eval(context)[name][0])
        return calc


def guide_velocity_indices(plant) -> list:
    """The velocity indices of the 4 roller guides' slider joints (their
    coordinates are s - s_0, so their speeds are s')."""
    joints = [plant.get_joint(index) for index in plant.GetJointIndices()]
    return [joint.velocity_start() for joint in joints
            if joint.name().startswith("slider_")]


class CylinderState(LeafSystem):
    """Input ``plant_state``; output ``actuator_state`` [l, l'] of the
    cylinder at the front pivot's theta and theta' (rigid kinematics,
    ``Actuation.kinematics``)."""

    def __init__(self, lift: "LiftPlant"):
        super().__init__()
        self._params = lift.params
        self._indices = lift.state_index(THETA_JOINT)
        # Kept: looking a port up costs as much as evaluating it.
        self._state = self.DeclareVectorInputPort(
            "plant_state", lift.plant.num_multibody_states())
        self.DeclareVectorOutputPort("actuator_state", 2, self._calc,
                                     {self.all_input_ports_ticket()})

    def _calc(self, context, output: BasicVector):
        x = self._state.Eval(context)
        i_q, i_v = self._indices
        output.SetFromVector(self._params.actuator_state(
            self._params.theta_0 + x[i_q], x[i_v]))


class CylinderDrive(LeafSystem):
    """Inputs ``control_force`` (the cylinder's force F, N) and
    ``plant_state``; output ``actuation``: the torques on the actuated
    pivots O and O' (``sdf_model.actuated_joints``). The cylinder is a
    massless two-force member from the ground pin G to the pin P on bar a_1
    of each pantograph, F/2 on each; bar a_1 hangs from the ground by its
    pivot, so the generalized force of F/2 along P - G is exactly the
    torque F/2 dl/dtheta on that pivot (virtual work: F/2 dl =
    F/2 dl/dtheta dtheta, and the pivot's angle is theta - theta_0)."""

    def __init__(self, lift: "LiftPlant"):
        super().__init__()
        plant, params = lift.plant, lift.params
        self._params = params
        self._n_q = plant.num_positions()
        joints = [plant.GetJointByName(name)
                  for name in actuated_joints("cylinder")]
        self._positions = [joint.position_start() for joint in joints]
        # The actuation vector's order: the actuators' joints.
        actuation_order = [
            plant.get_joint_actuator(index).joint().index()
            for index in plant.GetJointActuatorIndices()]
        self._order = [actuation_order.index(joint.index())
                       for joint in joints]
        # Kept: looking a port up costs as much as evaluating it.
        self._force = self.DeclareVectorInputPort("control_force", 1)
        self._state = self.DeclareVectorInputPort(
            "plant_state", plant.num_multibody_states())
        self.DeclareVectorOutputPort("actuation", len(joints), self._calc,
                                     {self.all_input_ports_ticket()})

    def _calc(self, context, output: BasicVector):
        force = self._force.Eval(context)[0]
        q = self._state.Eval(context)[:self._n_q]
        params = self._params
        torques = np.zeros(len(self._positions))
        for k, i_q in zip(self._order, self._positions):
            rate = params.actuator.kinematics(params,
                                              params.theta_0 + q[i_q])[1]
            torques[k] = 0.5 * force * rate
        output.SetFromVector(torques)


def _cylinder_kinematics(params, theta):
    """(l, dl/dtheta) of the cylinder at the symbolic angle ``theta``
    (``Actuation.kinematics``, written once for every scalar type)."""
    return params.actuator.kinematics(params, theta, cos=sym_cos,
                                      sin=sym_sin)


def _state_variables(plant) -> np.ndarray:
    """Symbolic variables of the plant's state x = [q; v]."""
    return np.array([Variable(f"x{k}")
                     for k in range(plant.num_multibody_states())])


def symbolic_cylinder_state(lift: "LiftPlant"):
    """``CylinderState``'s law as a stateless C++ SymbolicVectorSystem of
    x = [q; v] (for a diagram without continuous state, the SAP plant's:
    no Python per step)."""
    x = _state_variables(lift.plant)
    i_q, i_v = lift.state_index(THETA_JOINT)
    length, rate = _cylinder_kinematics(lift.params,
                                        lift.params.theta_0 + x[i_q])
    return symbolic_function(x, [length, rate * x[i_v]])


def symbolic_cylinder_drive(lift: "LiftPlant") -> Diagram:
    """``CylinderDrive``'s law as a stateless C++ SymbolicVectorSystem of
    [F; q; v] (the torque F/2 dl/dtheta on each actuated pivot, in the
    actuation vector's order), in a Diagram with CylinderDrive's ports."""
    plant, params = lift.plant, lift.params
    force = Variable("F")
    x = _state_variables(plant)
    joints = [plant.GetJointByName(name)
              for name in actuated_joints("cylinder")]
    order = [plant.get_joint_actuator(index).joint().index()
             for index in plant.GetJointActuatorIndices()]
    torques = [None] * len(joints)
    for joint in joints:
        rate = _cylinder_kinematics(
            params, params.theta_0 + x[joint.position_start()])[1]
        torques[order.index(joint.index())] = 0.5 * force * rate
    builder = DiagramBuilder()
    law = builder.AddNamedSystem(
        "law", symbolic_function([force, *x], torques))
    inputs = builder.AddNamedSystem("inputs", Multiplexer([1, len(x)]))
    builder.Connect(inputs.get_output_port(), law.get_input_port())
    builder.ExportInput(inputs.get_input_port(0), "control_force")
    builder.ExportInput(inputs.get_input_port(1), "plant_state")
    builder.ExportOutput(law.get_output_port(), "actuation")
    return builder.Build()


def guide_friction(v, indices, friction):
    """The Coulomb friction of the guides as generalized forces on the
    plant's velocities v (any scalar type): -F_C tanh(v_j / eps) on each
    guide's slider (``parameters.Friction``)."""
    tau = np.zeros(len(v), dtype=np.asarray(v).dtype)
    speeds = np.asarray([v[j] for j in indices])
    tau[indices] = -friction.coulomb * np.tanh(
        speeds / friction.regularization)
    return tau


def symbolic_guide_friction(plant, friction):
    """``GuideFriction``'s law (``guide_friction``) as a stateless C++
    SymbolicVectorSystem of x = [q; v], for a diagram without continuous
    state (the SAP plant's): no Python per step."""
    x = _state_variables(plant)
    v = x[plant.num_positions():]
    # numpy's object-array arithmetic on Drake's symbolic types leaves a
    # floating-point flag behind that it reports as invalid: nothing is
    # computed here but the expressions.
    with np.errstate(invalid="ignore"):
        tau = guide_friction(v, guide_velocity_indices(plant), friction)
    return symbolic_function(x, [Expression(0.0) + f for f in tau])


class GuideFriction(LeafSystem):
    """Input ``plant_state``; output ``generalized_force``: the guides'
    Coulomb friction (``guide_friction``), for the plant's applied
    generalized force input (``MultibodyPlant`` models viscous joint
    damping only)."""

    def __init__(self, plant, friction):
        super().__init__()
        self._friction = friction
        self._n_q = plant.num_positions()
        self._indices = guide_velocity_indices(plant)
        # Kept: looking a port up costs as much as evaluating it.
        state = self.DeclareVectorInputPort(
            "plant_state", plant.num_multibody_states())
        self.DeclareVectorOutputPort(
            "generalized_force", plant.num_velocities(),
            lambda context, out: out.SetFromVector(guide_friction(
                state.Eval(context)[self._n_q:],
                self._indices, self._friction)),
            {self.all_input_ports_ticket()})


class TreeJointForces(LeafSystem):
    """Inputs ``reaction_forces`` (the plant's: the spatial force on each
    joint's child body at the joint's child frame Jc, expressed in Jc) and
    ``plant_state``; output ``joint_forces``: the force each tree joint
    (``sdf_model.tree_joints``) applies to its mechanism body i, in the
    world frame. A discrete SAP plant includes its ball constraints' forces
    in these reactions; Drake reports the constraints' own forces nowhere.
    A slider's reaction includes what acts along it (its actuation and
    damping): the guide itself carries only the part across it, which is
    what is output (the actuator is reported on its own). With a cylinder
    (input ``control_force``), whose pin force on bar a_1 the plant applies
    as a torque on pivot O (``CylinderDrive``), the pin O's force is the
    reaction less the cylinder's force F/2 (P - G)/|P - G|."""

    def __init__(self, plant, params: LiftParameters):
        super().__init__()
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._joints = []
        self._cylinder = None
        if params.actuator.type == "cylinder":
            # Each cylinder's bar, pin P (in the bar's frame) and ground pin
            # G, by the tree joint that hangs its bar from the ground.
            mechanism = lift_mechanism(params)
            pivots = {plant.GetJointByName(name).child_body().name(): name
                      for name in actuated_joints("cylinder")}
            self._cylinder = {}
            for a in mechanism.actuators:
                bar = mechanism.bodies[a.body - 1].name
                self._cylinder[pivots[bar]] = (
                    plant.GetBodyByName(bar), np.asarray(a.point, float),
                    np.asarray(a.anchor, float))
        self.load_columns = tuple(
            f"{joint}.{axis}" for _, joint, _, _ in tree_joints(
                params.stages) for axis in ("fx", "fy", "fz"))
        for sdf, _, side, _ in tree_joints(params.stages):
            joint = plant.GetJointByName(sdf)
            axis = (np.asarray(joint.translation_axis(), float)
                    if isinstance(joint, PrismaticJoint) else None)
            self._joints.append((joint, 1.0 if side == "i" else -1.0, axis))
        self.DeclareAbstractInputPort(
            "reaction_forces",
            plant.get_reaction_forces_output_port().Allocate())
        self.DeclareVectorInputPort("plant_state",
                                    plant.num_multibody_states())
        self.takes_control_force = self._cylinder is not None
        """True: input ``control_force`` (port 2) must be connected."""
        if self.takes_control_force:
            self.DeclareVectorInputPort("control_force", 1)
        self.DeclareVectorOutputPort("joint_forces",
                                     len(self.load_columns), self._calc,
                                     {self.all_input_ports_ticket()})

    def _calc(self, context, output: BasicVector):
        reactions = self.get_input_port(0).Eval(context)
        self._plant.SetPositionsAndVelocities(
            self._context, self.get_input_port(1).Eval(context))
        forces = []
        for joint, sign, axis in self._joints:
            R_WJc = joint.frame_on_child().CalcRotationMatrixInWorld(
                self._context).matrix()
            force = R_WJc @ reactions[int(joint.index())].translational()
            if axis is not None:
                along = R_WJc @ axis
                force = force - (force @ along) * along
            if self._cylinder is not None and \
                    joint.name() in self._cylinder:
                bar, pin, anchor = self._cylinder[joint.name()]
                P = self._plant.EvalBodyPoseInWorld(self._context,
                                                    bar).multiply(pin)
                line = P - anchor
                F = self.get_input_port(2).Eval(context)[0]
                force = force - 0.5 * F * line / np.linalg.norm(line)
            forces.append(sign * force)
        output.SetFromVector(np.concatenate(forces))


class PlantLiftModel(Diagram, PlantOutputsModel):
    """The SDF plant as one Diagram (see the module docstring)."""

    label = "3D plant (SDF, SAP)"
    linearization_note = ("a discrete SAP plant, whose ball constraints "
                          "Drake solves in double only")
    marker = "o"
    is_discrete = True
    draws_itself = True
    expected_cost = 0.15
    gives_loads = True
    load_signals = ("joint_forces",)
    max_stages = None
    actuator_types = ("roller", "cylinder")
    on_wheels = True

    def __init__(self, params: LiftParameters,
                 plant_config: MultibodyPlantConfig | None = None,
                 meshcat=None,
                 visualization: VisualizationConfig | None = None,
                 stability=None):
        Diagram.__init__(self)
        builder = DiagramBuilder()
        lift = AddLiftPlant(builder, params, plant_config, stability)
        plant = lift.plant
        self._export_outputs(builder, lift, plant.get_state_output_port(),
                             plant.get_actuation_input_port())
        if params.friction.coulomb > 0:
            friction = builder.AddNamedSystem(
                "guide_friction",
                symbolic_guide_friction(plant, params.friction)
                if laws_are_stateless() else
                GuideFriction(plant, params.friction))
            builder.Connect(plant.get_state_output_port(),
                            friction.get_input_port())
            builder.Connect(friction.get_output_port(),
                            plant.get_applied_generalized_force_input_port())
        self._horizontal = None
        if stability is not None and (stability.wind.speed > 0
                                      or stability.manual_force > 0):
            from lift_drake.chassis import HorizontalLoads

            self._horizontal = builder.AddNamedSystem(
                "wind_and_manual_force",
                HorizontalLoads(lift))
            builder.Connect(self._horizontal.get_output_port(),
                            plant.get_applied_spatial_force_input_port())
        reactions = builder.AddNamedSystem("joint_forces",
                                           TreeJointForces(plant, params))
        # The tree joints' reactions; the ball closures' forces are not
        # reported by Drake.
        self.load_outputs = {"joint_forces": reactions.load_columns}
        if reactions.takes_control_force:
            builder.ConnectInput("control_force", reactions.get_input_port(2))
        builder.Connect(plant.get_reaction_forces_output_port(),
                        reactions.get_input_port(0))
        builder.Connect(plant.get_state_output_port(),
                        reactions.get_input_port(1))
        builder.ExportOutput(reactions.get_output_port(), "joint_forces")
        self.lcm = None
        if meshcat is not None or visualization is not None:
            # The diagram keeps a raw pointer to the LCM: it lives here.
            self.lcm = DrakeLcm("memq://lift_drake")
            ApplyVisualizationConfig(
                visualization or VisualizationConfig(), builder,
                plant=plant, scene_graph=lift.scene_graph, meshcat=meshcat,
                lcm=self.lcm)
            if meshcat is not None:
                from lift_drake.visualization import frame_lift

                frame_lift(meshcat, params)
        builder.BuildInto(self)
        self.set_name("plant_model")

    @classmethod
    def check_scenario(cls, scenario) -> None:
        check_plant_config(scenario.plant)
        limit = stable_time_step(scenario)
        if scenario.plant.time_step > limit:
            raise PlantConfigError(
                f"plant.time_step = {scenario.plant.time_step!r} s is too "
                f"long for this loop: its fastest pole needs a step below "
                f"{limit:.3g} s (2 / |pole| of eqs. 68-71 with the "
                "controller's gains)")
        lift = scenario.lift.validate()
        if not lift.load.is_rigid:
            # SAP steps the mount's springs explicitly (symplectic Euler:
            # stable while omega dt < 2 for an undamped spring); the mode
            # of the lighter axis decides.
            inertia = min(mount_inertias(lift, lift.inertia.load_mass))
            omega = math.sqrt(lift.load.tilt_stiffness / inertia)
            step = scenario.plant.time_step
            if omega * step > MOUNT_STABILITY:
                raise PlantConfigError(
                    f"lift.load.tilt_stiffness = "
                    f"{lift.load.tilt_stiffness:g} N m/rad is too stiff for "
                    f"plant.time_step = {step:g} s: the load mount's mode "
                    f"({omega:.4g} rad/s) needs k_t <= "
                    f"{(MOUNT_STABILITY / step) ** 2 * inertia:.3g} N m/rad "
                    f"at this step, or a step <= "
                    f"{MOUNT_STABILITY / omega:.3g} s (omega dt <= "
                    f"{MOUNT_STABILITY:g}); continuous_plant has no such "
                    "limit")

    @classmethod
    def from_scenario(cls, scenario, meshcat=None) -> "PlantLiftModel":
        return cls(scenario.lift, scenario.plant, meshcat,
                   scenario.visualization,
                   scenario.stability if scenario.stability.on_wheels
                   else None)

    def SetRestState(self, context, height: float) -> None:
        self.lift.set_height(
            self.lift.plant.GetMyMutableContextFromRoot(context), height)
        if self._horizontal is not None:
            self._horizontal.set_height(
                self._horizontal.GetMyMutableContextFromRoot(context),
                height)

    def timed_events(self, scenario) -> list:
        """(time, what, action(root context)) of the ground giving way
        under a wheel at a pothole's time (``lift_drake.chassis``)."""
        lift = self.lift
        if lift.chassis is None:
            return []
        plant = lift.plant
        events = []
        for joint, feature in lift.potholes:
            def unlock(context, joint=joint):
                joint.Unlock(plant.GetMyMutableContextFromRoot(context))
            events.append((feature.time, f"the ground under "
                           f"wheel_{feature.wheel} gave way (a pothole "
                           f"{feature.depth:g} m deep)", unlock))
        return sorted(events, key=lambda e: e[0])

    def SetLiftParameters(self, context, lift: LiftParameters) -> None:
        plant = self.lift.plant
        own = plant.GetMyMutableContextFromRoot(context)
        self.lift.set_load_mass(own, lift.inertia.load_mass)
        # The mount's damping ratio holds at the context's load mass.
        for joint, c in zip(self.lift.mount,
                            mount_damping(lift, lift.inertia.load_mass)):
            joint.SetDamping(own, c)

    agreement_tolerance = 5e-3
    """SAP's time stepping is first order and its loop closures compliant:
    at 1 ms the platform lies 3.6e-3 m from the minimal model's at the
    force peak (halving with the step, tests/test_agreement.py)."""
    rest_tolerance = 1e-12
    """Posed from the mechanism's exact configuration: the closure gaps are
    round-off (measured 5e-15 m), far below SAP's compliance (1e-6 m)."""

    def RestAccelerations(self, context) -> np.ndarray:
        """The rigid plant's accelerations with the closures as exact
        constraints (the SAP plant's continuous-time limit): M a = tau +
        J^T lambda with J a = 0 at zero velocity, tau the gravity, the
        actuation and the joint damping (zero at rest). J is rank
        deficient (one stage: 15 rows, rank 8): a least-squares solve for
        lambda. The welded base only: on wheels the rest also balances
        the tyres' contact forces, which this check does not model."""
        if self.lift.chassis is not None:
            raise UserError("RestAccelerations is for the welded base: on "
                            "wheels (stability.on_wheels) the tyres' contact "
                            "forces hold the chassis")
        plant = self.lift.plant
        own = plant.GetMyMutableContextFromRoot(context)
        plant.SetVelocities(own, np.zeros(plant.num_velocities()))
        M = plant.CalcMassMatrix(own)
        u = plant.get_actuation_input_port().Eval(own)
        forces = MultibodyForces(plant)        # gravity, the mount's springs
        plant.CalcForceElementsContribution(own, forces)
        tau = (plant.CalcGeneralizedForces(own, forces)
               + plant.MakeActuationMatrix() @ u)
        J = self.lift.constraint_jacobian(own)
        M_inv_tau = np.linalg.solve(M, tau)
        M_inv_JT = np.linalg.solve(M, J.T)
        lam = np.linalg.lstsq(J @ M_inv_JT, -J @ M_inv_tau, rcond=1e-12)[0]
        return M_inv_tau + M_inv_JT @ lam

    def residual_at_rest(self, context) -> float:
        return float(self.GetOutputPort("constraint_violation").Eval(
            self.GetMyContextFromRoot(context))[0])
