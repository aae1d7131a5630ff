"""The 3D lift as a Drake MultibodyPlant loaded from SDF (Sections 3 and 5).

``AddLiftPlant`` parses the SDF of ``lift_drake.sdf_model`` into a discrete
``MultibodyPlant`` with the SAP solver, which enforces the five
``drake:ball_constraint`` loop closures (compliantly: their violation shrinks
with the time step). ``LiftPlant`` holds the plant and reads the paper's
quantities theta, theta', h, h', s, s' off its state.

The plant's joint coordinates are displacements from Table 4's configuration:
every pivot angle is theta - theta_0 and every slider position s - s_0.
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (AddMultibodyPlant, MultibodyPlant,
                                     MultibodyPlantConfig)
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.primitives import AffineSystem

from lift_drake.parameters import LiftParameters, check_height
from lift_drake.sdf_model import ACTUATED_JOINT, ball_constraints, \
    lift_sdf_text

PIVOTS = ("pivot_O", "pivot_A", "pivot_D", "pivot_O_rear", "pivot_A_rear")
SLIDERS = ("slider_A", "slider_B", "slider_A_rear", "slider_B_rear")


def default_plant_config() -> MultibodyPlantConfig:
    """SAP, 1 ms (Table 7's output step): constraints need a discrete plant
    with the SAP solver. Output ports unsampled: the lift reads only the
    state port, whose value is the same either way, and skipping the
    sampled copies saves about 10 % per step."""
    return MultibodyPlantConfig(time_step=1e-3,
                                discrete_contact_approximation="sap",
                                use_sampled_output_ports=False)


class PlantConfigError(ValueError):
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


def _roll_pitch(R) -> np.ndarray:
    """(roll, pitch) of the platform's rotation matrix R relative to level;
    Table 4: the platform's local x is global X, its local y global Z."""
    x_axis, y_axis = R[:, 0], R[:, 1]
    return np.array([math.atan2(-y_axis[1], y_axis[2]),
                     math.atan2(x_axis[2], x_axis[0])])


@dataclass
class LiftPlant:
    """A lift MultibodyPlant and the helpers that read the paper's
    quantities off it. Built by ``AddLiftPlant``."""

    plant: MultibodyPlant
    scene_graph: object
    params: LiftParameters

    def __post_init__(self):
        # Handles looked up once: the measurements run at every sample.
        plant = self.plant
        self._platform = plant.GetBodyByName("platform")
        self._pivot = plant.GetJointByName("pivot_O")
        self._slider = plant.GetJointByName(ACTUATED_JOINT)
        self._balls = [
            (plant.GetBodyByName(name_A), np.array(p_AP, float),
             plant.GetBodyByName(name_B), np.array(p_BQ, float))
            for name_A, p_AP, name_B, p_BQ in ball_constraints(self.params)]
        # The same closures as index arrays for _closure_points().
        self._ball_A = np.array([int(b.index()) for b, *_ in self._balls])
        self._ball_B = np.array([int(b.index()) for _, _, b, _ in
                                 self._balls])
        self._ball_p_AP = np.array([p for _, p, _, _ in self._balls])
        self._ball_p_BQ = np.array([p for *_, p in self._balls])

    def joint(self, name: str):
        return self.plant.GetJointByName(name)

    @property
    def actuated_joint(self):
        return self.joint(ACTUATED_JOINT)

    def state_index(self, joint_name: str) -> tuple[int, int]:
        """(position index, velocity index) of a 1-DOF joint in the plant's
        state vector x = [q; v]."""
        joint = self.joint(joint_name)
        return (joint.position_start(),
                self.plant.num_positions() + joint.velocity_start())

    # --- configurations ---------------------------------------------------

    def consistent_positions(self, height: float) -> np.ndarray:
        """Joint positions q with the platform at ``height`` and every loop
        closed (eqs. 17-21: theta = asin(h/L), s = L cos(theta))."""
        params = self.params
        check_height("height", height, params.L)
        theta = math.asin(height / params.L)
        q = np.zeros(self.plant.num_positions())
        for name in PIVOTS:
            q[self.joint(name).position_start()] = theta - params.theta_0
        for name in SLIDERS:
            q[self.joint(name).position_start()] = \
                params.L * math.cos(theta) - params.s_0
        return q

    def set_height(self, plant_context, height: float) -> None:
        """Puts the plant at rest at platform ``height``, all constraints
        satisfied (h must lie in (0, L))."""
        self.plant.SetPositions(plant_context,
                                self.consistent_positions(height))
        self.plant.SetVelocities(plant_context,
                                 np.zeros(self.plant.num_velocities()))

    # --- measurements -----------------------------------------------------

    def lift_state(self, plant_context) -> np.ndarray:
        """[theta, theta', h, h', s, s'] of the plant: theta from the front
        left bar's pivot O, s from the actuated roller's slider, h and h'
        from the platform centroid's world pose and velocity."""
        plant, params = self.plant, self.params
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
        """(roll, pitch) of the platform relative to level (rad): the
        platform should stay level, up to the constraints' compliance."""
        return _roll_pitch(self.plant.EvalBodyPoseInWorld(
            plant_context, self._platform).rotation().matrix())

    def measure(self, plant_context) -> tuple[np.ndarray, float, float]:
        """(lift_state, largest constraint violation, largest platform
        tilt): what a run records at every sample."""
        return (self.lift_state(plant_context),
                self.constraint_violations(plant_context).max(),
                np.abs(self.platform_tilt(plant_context)).max())

    def _closure_points(self, plant_context):
        """(p_WP, p_WQ), each (5, 3): the two points of every ball
        constraint in world, in the order of ``sdf_model.ball_constraints``
        (one evaluation of all body poses)."""
        poses = self.plant.get_body_poses_output_port().Eval(plant_context)
        X = np.array([pose.GetAsMatrix34() for pose in poses])
        A, B = X[self._ball_A], X[self._ball_B]
        return (np.einsum("bij,bj->bi", A[:, :, :3], self._ball_p_AP)
                + A[:, :, 3],
                np.einsum("bij,bj->bi", B[:, :, :3], self._ball_p_BQ)
                + B[:, :, 3])

    def constraint_violations(self, plant_context) -> np.ndarray:
        """|p_WP - p_WQ| (m) for each ball constraint (E, B, E', B', D')."""
        p_WP, p_WQ = self._closure_points(plant_context)
        return np.linalg.norm(p_WP - p_WQ, axis=1)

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

    def roller_state_gain(self) -> tuple[np.ndarray, np.ndarray]:
        """(D, y0) with [s, s'] = D x + y0 for the plant state x = [q; v]."""
        i_q, i_v = self.state_index(ACTUATED_JOINT)
        D = np.zeros((2, self.plant.num_multibody_states()))
        D[0, i_q] = 1.0
        D[1, i_v] = 1.0
        return D, np.array([self.params.s_0, 0.0])


def AddLiftPlant(builder, params: LiftParameters,
                 plant_config: MultibodyPlantConfig | None = None
                 ) -> LiftPlant:
    """Adds the lift's MultibodyPlant (and a SceneGraph) to ``builder``,
    parsed from the SDF that ``lift_sdf_text(params)`` writes, finalized.

    ``plant_config`` defaults to ``default_plant_config()`` (SAP, 1 ms);
    anything else than a discrete SAP plant raises PlantConfigError.
    """
    params.validate()
    config = plant_config or default_plant_config()
    check_plant_config(config)
    plant, scene_graph = AddMultibodyPlant(config, builder)
    Parser(plant).AddModelsFromString(lift_sdf_text(params), "sdf")
    # Table 3's g (Drake's default is 9.81).
    plant.mutable_gravity_field().set_gravity_vector([0, 0, -params.g])
    plant.Finalize()
    lift = LiftPlant(plant, scene_graph, params)
    default_q = lift.consistent_positions(params.physical.initial_height)
    for name in PIVOTS + SLIDERS:
        joint = lift.joint(name)
        joint.set_default_positions([default_q[joint.position_start()]])
    return lift


class LiftStateObserver(LeafSystem):
    """Input ``plant_state`` x = [q; v]; output ``lift_state`` =
    [theta, theta', h, h', s, s'] (``LiftPlant.lift_state``)."""

    def __init__(self, lift: LiftPlant):
        super().__init__()
        self._lift = lift
        self._plant_context = lift.plant.CreateDefaultContext()
        self.DeclareVectorInputPort("plant_state",
                                    lift.plant.num_multibody_states())
        self.DeclareVectorOutputPort("lift_state", 6, self._calc)

    def _calc(self, context, output: BasicVector):
        x = self.get_input_port().Eval(context)
        self._lift.plant.SetPositionsAndVelocities(self._plant_context, x)
        output.SetFromVector(self._lift.lift_state(self._plant_context))


def AddRollerStateOutput(builder, lift: LiftPlant):
    """Adds the affine map plant state -> [s, s'] (what the PD measures);
    returns the system, whose output is ``roller_state``."""
    D, y0 = lift.roller_state_gain()
    n = lift.plant.num_multibody_states()
    roller = AffineSystem(A=np.zeros((0, 0)), B=np.zeros((0, n)),
                          f0=np.zeros(0), C=np.zeros((2, 0)), D=D, y0=y0)
    builder.AddNamedSystem("roller_state", roller)
    builder.Connect(lift.plant.get_state_output_port(),
                    roller.get_input_port())
    return roller
