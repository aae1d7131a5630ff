"""The lift on its chassis in the SAP plant: a free body on compliant
wheels on sloped ground (``stability.on_wheels``), for dynamic stability.

With ``on_wheels`` the SDF's ground link is the chassis
(``sdf_model.lift_sdf_text(params, chassis)``): a free body (Drake's
quaternion floating joint) with the chassis's mass and inertia and a
braked sphere per wheel, touching the contact plane at the wheel's point.
``add_ground`` adds the ground: a slab whose top face, through the world's
origin, has the contact frame's z as its normal, ``stability.ground_rotation`` of
the slopes, so that gravity stays the world's -z. The tyres are SAP's
compliant point contact: the normal force is the linear Kelvin-Voigt law

    f_n = max(0, k (phi + tau phi'))          tau = c / k

of the penetration phi (Castro, Permenter and Han, "An Unconstrained
Convex Formulation of Compliant Contact", IEEE Transactions on Robotics
39(2), 2023, eq. 16 and Section VII; Drake's ``DiscreteContactApproximation``
documentation), with the tyre's stiffness k and damping c of
``ChassisConfig``; the ground is rigid (its stiffness 1e15 N/m in series
with the tyre's). Friction is SAP's regularized Coulomb friction with the
tyres' coefficient.

What a run on wheels records beside the lift's signals, all computed from
the logged plant state afterwards (``ChassisOutputs``), so no Python runs
per step:

* ``lift_state``, ``platform_tilt`` relative to the chassis (the lift's
  own motion, as with the welded base);
* ``chassis_tilt``: the angle between the chassis's normal and the
  vertical (rad): on the slope at rest, the slope's;
* ``wheel_reactions``: each wheel's normal force, the law above at the
  state's penetration and its rate (N; 0: the wheel is off the ground);
* ``tip_margin``: the horizontal distance (m) from the whole machine's
  centre of gravity to the nearest tipping line (an edge of the support
  polygon of the wheels' contact points, seen from above), positive
  inside. It passes zero at the tipping angle, where gravity's moment
  about that line turns from stabilizing to overturning: a run stops
  there with the status ``tipped`` (``simulation.simulate`` raises
  ``errors.Tipped``; ``lift-drake run`` exits with 3, a sweep's case is
  ``failed``).

The rest state at a height (``rest_pose``) puts the chassis where the
static analysis's tyre law puts it: the deflections N_i / k of
``stability.wheel_reactions`` for the machine's own weight and centre of
gravity, a plane, as a small rotation and a sinking of the chassis.
"""

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem

from lift_drake.sdf_model import GROUND, MODEL_NAME, PLATFORM
from lift_drake.stability import (StabilityConfig, convex_hull,
                                  ground_rotation, wheel_reactions)

GROUND_STIFFNESS = 1e15
"""N/m: the ground's point-contact stiffness, in series with the tyre's:
it changes the tyre's by 1 part in 1e9 at 1e6 N/m."""

GROUND_SIZE, GROUND_DEPTH = 200.0, 1.0
"""m: the ground is a slab this wide and deep, its top face the contact
plane through the world's origin."""

OUTPUTS = {"chassis_tilt": 1, "tip_margin": 1}
"""The chassis's scalar outputs (beside one ``wheel_reactions`` column per
wheel)."""


def add_ground(plant, config: StabilityConfig) -> None:
    """Registers the sloped ground on ``plant``'s world body (before
    Finalize): a rigid half-space with the tyres' friction."""
    from pydrake.geometry import (AddContactMaterial, Box,
                                  ProximityProperties)
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.plant import CoulombFriction

    properties = ProximityProperties()
    mu = config.chassis.friction
    AddContactMaterial(friction=CoulombFriction(mu, mu),
                       point_stiffness=GROUND_STIFFNESS,
                       properties=properties)
    properties.AddProperty("material", "relaxation_time", 0.0)
    # A slab rather than Drake's HalfSpace, which the deformable solver
    # warns about at every registration.
    R = ground_rotation(config)
    pose = RigidTransform(RotationMatrix(R), R @ [0.0, 0.0, -GROUND_DEPTH / 2])
    plant.RegisterCollisionGeometry(
        plant.world_body(), pose, Box(GROUND_SIZE, GROUND_SIZE, GROUND_DEPTH),
        "ground", properties)
    # Drawn smaller: meshcat's camera frames what it draws.
    plant.RegisterVisualGeometry(
        plant.world_body(), RigidTransform(
            RotationMatrix(R), R @ [0.6, 0.5, -0.005]),
        Box(8.0, 8.0, 0.01), "ground", [0.75, 0.78, 0.72, 1.0])


class ChassisOutputs:
    """The chassis's signals (the module docstring) from the world
    kinematics of many plant states (``TreeKinematics.calc``)."""

    def __init__(self, plant, config: StabilityConfig, chassis_body):
        chassis = config.chassis
        self.config = config
        self.k = chassis.tyre_stiffness
        self.c = chassis.tyre_damping
        self.r = chassis.wheel_radius
        self.index = int(chassis_body.index())
        self.normal = ground_rotation(config)[:, 2]
        wheels = np.asarray(chassis.wheels, float)
        self.wheels = np.column_stack([
            wheels, np.full(len(wheels), self.r - chassis.deck_height)])
        """The wheels' centres in the chassis frame (the stack's base)."""
        hull = convex_hull(wheels)
        self.hull = [int(np.flatnonzero((np.abs(wheels - point) < 1e-12)
                                        .all(axis=1))[0]) for point in hull]
        """The support polygon's corners, counter-clockwise: wheel
        indices."""
        from pydrake.multibody.tree import BodyIndex

        bodies = [plant.get_body(BodyIndex(i))
                  for i in range(plant.num_bodies())]
        world = int(plant.world_body().index())
        self.masses = np.array([0.0 if int(b.index()) == world
                                else b.default_mass() for b in bodies])
        self.coms = np.array([np.zeros(3) if int(b.index()) == world
                              else b.default_com() for b in bodies])
        self.names = tuple(f"wheel_{k + 1}" for k in range(len(wheels)))

    def set_mass(self, body_index: int, mass: float) -> None:
        """A body's mass as the context has it (the load's)."""
        self.masses[body_index] = mass

    def calc(self, R, p, w, v) -> dict:
        """``chassis_tilt`` (N, 1), ``wheel_reactions`` (N, n_wheels) and
        ``tip_margin`` (N, 1) of the world kinematics (R, p, w, v) of every
        body (``TreeKinematics.calc``)."""
        k = self.index
        R_G, p_G, w_G, v_G = R[:, k], p[:, k], w[:, k], v[:, k]
        tilt = np.arccos(np.clip(R_G[:, 2, 2], -1.0, 1.0))
        centres = p_G[:, None] + np.einsum("nij,wj->nwi", R_G, self.wheels)
        speeds = v_G[:, None] + np.cross(w_G[:, None], centres - p_G[:, None])
        phi = self.r - centres @ self.normal
        reactions = np.maximum(0.0, self.k * phi - self.c * (
            speeds @ self.normal))
        points = centres - self.r * self.normal
        com = p + np.einsum("nbij,bj->nbi", R, self.coms)
        cog = np.einsum("b,nbi->ni", self.masses, com) / self.masses.sum()
        corners = points[:, self.hull, :2]
        edges = np.roll(corners, -1, axis=1) - corners
        rel = cog[:, None, :2] - corners
        distance = (edges[..., 0] * rel[..., 1] - edges[..., 1] * rel[..., 0]
                    ) / np.linalg.norm(edges, axis=2)
        return {"chassis_tilt": tilt[:, None], "wheel_reactions": reactions,
                "tip_margin": distance.min(axis=1)[:, None]}


class HorizontalLoads(LeafSystem):
    """The wind and the manual force of ``stability.horizontal_loads``
    toward ``wind_direction`` as the plant's externally applied spatial
    forces (output ``spatial_forces``): the platform's wind at half the
    rail height and the manual force at rail height above the platform's
    centre, on the platform; the stack's wind split evenly over the bars,
    each at its centre (their mean height is the stack's mid-height).

    The forces are numeric parameters of the context, set for the run's
    start height (``set_height``): the stack's wind area is its envelope's
    at that height (a run that raises the lift under wind keeps it). The
    output depends on the parameters only, so Drake computes it once per
    run, not per step."""

    def __init__(self, lift_plant):
        super().__init__()
        from pydrake.multibody.plant import ExternallyAppliedSpatialForce

        plant, config = lift_plant.plant, lift_plant.stability
        self._lift_plant = lift_plant
        self._bars = [plant.GetBodyByName(name) for name in
                      (plant.get_body(i).name() for i in
                       plant.GetBodyIndices(plant.GetModelInstanceByName(
                           MODEL_NAME))) if "_bar" in name]
        self._platform = plant.GetBodyByName(PLATFORM)
        # The platform's frame in the stack's base frame is level (its
        # rotation constant): the points above its centre, in its frame.
        context = plant.CreateDefaultContext()
        X_GP = plant.EvalBodyPoseInWorld(
            context, plant.GetBodyByName(GROUND)).inverse() @ \
            plant.EvalBodyPoseInWorld(context, self._platform)
        R_PG = X_GP.rotation().inverse().matrix()
        self._points = [R_PG @ [0, 0, config.rail_height / 2],
                        R_PG @ [0, 0, config.rail_height]]
        self._parameter = self.DeclareNumericParameter(
            BasicVector(np.zeros(9)))
        self._force_type = ExternallyAppliedSpatialForce
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: Value[list[ExternallyAppliedSpatialForce]](),
            self._calc, {self.all_parameters_ticket()})

    def set_height(self, context, height: float) -> None:
        """The forces at ``height`` in ``context`` (this system's)."""
        (_, platform), (_, stack), (_, manual) = \
            self._lift_plant.horizontal_loads(height)
        context.get_mutable_numeric_parameter(self._parameter).SetFromVector(
            np.concatenate([platform, stack / len(self._bars), manual]))

    def _calc(self, context, output) -> None:
        from pydrake.multibody.math import SpatialForce

        f = context.get_numeric_parameter(self._parameter).value()
        forces = []
        for body, point, force in (
                [(self._platform, self._points[0], f[0:3]),
                 (self._platform, self._points[1], f[6:9])]
                + [(bar, np.zeros(3), f[3:6]) for bar in self._bars]):
            applied = self._force_type()
            applied.body_index = body.index()
            applied.p_BoBq_B = point
            applied.F_Bq_W = SpatialForce(np.zeros(3), force)
            forces.append(applied)
        output.set_value(forces)


def rest_pose(config: StabilityConfig, weight: float,
              center_of_gravity: np.ndarray, loads=()) -> np.ndarray:
    """The floating joint's q = [quaternion w x y z; position] (world) of
    the chassis at rest on its tyres under the whole machine's ``weight``
    (N) at
    ``center_of_gravity`` (m, the stack's base frame with the chassis
    undeflected) and the further ``loads`` [(point, force)] (the wind and
    the manual force, ``stability.horizontal_loads``: points in the base
    frame, forces in the world): the deflections N_i / k of
    ``stability.wheel_reactions``
    form a plane phi = w + a y + b x over the contact points, which is the
    chassis sunk by w and turned by -a about x and b about y (first order
    in the angles, the tyre law's own order)."""
    from pydrake.math import RollPitchYaw, RotationMatrix

    chassis = config.chassis
    deck = np.array([0.0, 0.0, chassis.deck_height])
    R = ground_rotation(config)
    gravity = R.T @ np.array([0.0, 0.0, -weight])
    wheels = np.asarray(chassis.wheels, float)
    k = chassis.tyre_stiffness
    reactions = wheel_reactions(wheels, k, [
        (center_of_gravity + deck, gravity),
        *((point + deck, R.T @ force) for point, force in loads)])
    x, y = wheels[:, 0], wheels[:, 1]
    w, a, b = np.linalg.lstsq(np.column_stack([np.ones_like(x), y, x]),
                              reactions / k, rcond=None)[0]
    R_CS = RollPitchYaw(-a, b, 0.0).ToRotationMatrix().matrix()
    p_CS = deck - [0.0, 0.0, w]
    R_WS = RotationMatrix(R @ R_CS)
    return np.concatenate([R_WS.ToQuaternion().wxyz(), R @ p_CS])


def tip_angle_note(margin: float) -> str:
    """The status line's reason for a run that tipped."""
    return (f"the machine tipped over: its centre of gravity passed "
            f"{-margin:.3g} m beyond a tipping line (an edge of the wheels' "
            "support polygon)")

