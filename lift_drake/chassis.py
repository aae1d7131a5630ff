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
gravity, the wind and the manual force, a plane, as a small rotation and
a sinking of the chassis.

**Ground features** (``stability.ground_features``): the ground is then a
pad under each wheel; a curb's is raised by its height, a pothole's is a
body on a prismatic joint along the ground's normal, limited to
[-depth, 0] and locked (SAP's joint locking) until the feature's time,
when ``PlantLiftModel.timed_events`` unlocks it and the wheel drops onto
the hole's bottom.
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

PAD_SIZE = 0.6
"""m: the side of the pad under each wheel when the ground has features
(``add_ground``; smaller for wheels closer than that)."""
PAD_MASS = 10.0
"""kg: a pothole's pad, light so that it falls away faster than the
wheel (under gravity and the wheel's load) when the ground gives way."""
FEATURES_INSTANCE = "ground_features"
"""The model instance of the potholes' pads."""



def pothole_name(wheel: int) -> str:
    """The name of the pad body and of its joint under ``wheel`` (1 for
    the first) when the ground gives way there."""
    return f"pothole_{wheel}"


def add_ground(plant, config: StabilityConfig) -> None:
    """Registers the sloped ground on ``plant`` (before Finalize): a rigid
    slab with the tyres' friction, or, with ground features, a pad under
    each wheel (``PAD_SIZE`` square): a curb's raised by its height, a
    pothole's a body on a prismatic joint along the ground's normal
    limited to [-depth, 0], locked until the ground gives way
    (``pothole_joints``)."""
    from pydrake.geometry import (AddContactMaterial, Box,
                                  ProximityProperties)
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.plant import CoulombFriction
    from pydrake.multibody.tree import (FixedOffsetFrame, PrismaticJoint,
                                        SpatialInertia, UnitInertia)

    properties = ProximityProperties()
    mu = config.chassis.friction
    AddContactMaterial(friction=CoulombFriction(mu, mu),
                       point_stiffness=GROUND_STIFFNESS,
                       properties=properties)
    properties.AddProperty("material", "relaxation_time", 0.0)
    R = ground_rotation(config)
    world = plant.world_body()
    # Drawn smaller: meshcat's camera frames what it draws.
    plant.RegisterVisualGeometry(
        world, RigidTransform(RotationMatrix(R), R @ [0.6, 0.5, -0.005]),
        Box(8.0, 8.0, 0.01), "ground", [0.75, 0.78, 0.72, 1.0])
    if not config.ground_features:
        # A slab rather than Drake's HalfSpace, which the deformable
        # solver warns about at every registration.
        plant.RegisterCollisionGeometry(
            world, RigidTransform(RotationMatrix(R),
                                  R @ [0.0, 0.0, -GROUND_DEPTH / 2]),
            Box(GROUND_SIZE, GROUND_SIZE, GROUND_DEPTH), "ground",
            properties)
        return
    potholes = {f.wheel - 1: f for f in config.ground_features
                if f.type == "pothole"}
    heights = support_heights(config)
    instance = plant.AddModelInstance(FEATURES_INSTANCE)
    wheels = np.asarray(config.chassis.wheels, float)
    gaps = np.linalg.norm(wheels[:, None] - wheels[None], axis=2)
    # Pads apart, so that a falling pad touches no other.
    side = min(PAD_SIZE, 0.9 * gaps[gaps > 0].min())
    pad = Box(side, side, GROUND_DEPTH)
    below = RigidTransform([0.0, 0.0, -GROUND_DEPTH / 2])
    for k, (x, y) in enumerate(config.chassis.wheels):
        X_WT = RigidTransform(RotationMatrix(R), R @ [x, y, heights[k]])
        if k not in potholes:
            plant.RegisterCollisionGeometry(world, X_WT @ below, pad,
                                            f"pad_{k + 1}", properties)
            plant.RegisterVisualGeometry(world, X_WT @ below, pad,
                                         f"pad_{k + 1}",
                                         [0.6, 0.6, 0.58, 1.0])
            continue
        name = pothole_name(k + 1)
        body = plant.AddRigidBody(
            name, instance, SpatialInertia(
                PAD_MASS, np.zeros(3), UnitInertia.SolidBox(
                    side, side, GROUND_DEPTH)))
        plant.RegisterCollisionGeometry(body, below, pad, name, properties)
        plant.RegisterVisualGeometry(body, below, pad, name,
                                     [0.5, 0.4, 0.35, 1.0])
        top = plant.AddFrame(FixedOffsetFrame(
            f"{name}_top", world.body_frame(), X_WT))
        plant.AddJoint(PrismaticJoint(
            name, top, body.body_frame(), [0.0, 0.0, 1.0],
            -potholes[k].depth, 0.0))


def pothole_joints(plant, config: StabilityConfig) -> list:
    """(joint, feature) of each pothole of ``config``: the prismatic
    joints that hold its pad until the ground gives way."""
    return [(plant.GetJointByName(pothole_name(f.wheel)), f)
            for f in config.ground_features if f.type == "pothole"]


class ChassisOutputs:
    """The chassis's signals (the module docstring) from the world
    kinematics of many plant states (``TreeKinematics.calc``)."""

    def __init__(self, plant, config: StabilityConfig, chassis_body):
        chassis = config.chassis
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
        lift = plant.GetModelInstanceByName(MODEL_NAME)
        # The machine's bodies only: not the world, not the ground's pads.
        self.masses = np.array([b.default_mass() if b.model_instance() == lift
                                else 0.0 for b in bodies])
        self.coms = np.array([b.default_com() if b.model_instance() == lift
                              else np.zeros(3) for b in bodies])
        self.support = support_heights(config)
        """Each wheel's ground height (m): a curb's, or 0."""
        self.pads = [(f.wheel - 1, int(plant.GetBodyByName(
            pothole_name(f.wheel)).index())) for f in config.ground_features
            if f.type == "pothole"]
        """(wheel, pad body) of each pothole: the ground under that wheel
        is its pad's top, which moves."""
        self.columns = {"chassis_tilt": ("chassis_tilt",),
                        "tip_margin": ("tip_margin",),
                        "wheel_reactions": tuple(
                            f"wheel_{k + 1}" for k in range(len(wheels)))}
        """Output name -> its columns: what ``calc`` returns."""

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
        support = np.tile(self.support, (len(R_G), 1))
        support_speed = np.zeros_like(support)
        for wheel, pad in self.pads:
            support[:, wheel] = p[:, pad] @ self.normal
            support_speed[:, wheel] = v[:, pad] @ self.normal
        phi = self.r + support - centres @ self.normal
        reactions = np.maximum(0.0, self.k * phi - self.c * (
            speeds @ self.normal - support_speed))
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
        bodies = map(plant.get_body, plant.GetBodyIndices(
            plant.GetModelInstanceByName(MODEL_NAME)))
        self._bars = [body for body in bodies if "_bar" in body.name()]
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
    (N) at ``center_of_gravity`` (m, the stack's base frame with the
    chassis undeflected) and the further ``loads`` [(point, force)] (the
    wind and the manual force, ``stability.horizontal_loads``: points in
    the base frame, forces in the world), on the supports' heights (a
    curb's, ``support_heights``): the deflections N_i / k of
    ``stability.wheel_reactions`` less the supports form a plane w + a y +
    b x over the contact points, which is the chassis sunk by w and turned
    by -a about x and b about y; a wheel whose reaction would pull lifts
    off and the plane is found on the others (three at least). The loads
    are taken in the chassis so turned and the plane found again until it
    turns by less than 1e-12 rad (a curb turns it by degrees; on level
    supports one pass moves it by the angles squared)."""
    from pydrake.math import RollPitchYaw, RotationMatrix

    chassis = config.chassis
    deck = np.array([0.0, 0.0, chassis.deck_height])
    R = ground_rotation(config)
    forces = [(center_of_gravity + deck, R.T @ [0.0, 0.0, -weight]),
              *((point + deck, R.T @ force) for point, force in loads)]
    wheels = np.asarray(chassis.wheels, float)
    support = support_heights(config)
    k = chassis.tyre_stiffness
    x, y = wheels[:, 0], wheels[:, 1]
    plane = np.column_stack([np.ones_like(x), y, x])
    R_CS, angles = np.eye(3), np.zeros(2)
    for _ in range(50):
        turned = [(point, R_CS.T @ force) for point, force in forces]
        active = np.ones(len(wheels), bool)
        while True:
            # A wheel that would have to pull lifts off: the machine rests
            # on the others (three at least span the support).
            reactions = wheel_reactions(wheels[active], k, turned,
                                        support[active])
            if reactions.min() >= 0 or active.sum() <= 3:
                break
            active[np.flatnonzero(active)[np.argmin(reactions)]] = False
        w, a, b = np.linalg.lstsq(plane[active], reactions / k
                                  - support[active], rcond=None)[0]
        R_CS = RollPitchYaw(-a, b, 0.0).ToRotationMatrix().matrix()
        if np.abs(np.array([a, b]) - angles).max() < 1e-12:
            break
        angles = np.array([a, b])
    p_CS = deck - [0.0, 0.0, w]
    R_WS = RotationMatrix(R @ R_CS)
    return np.concatenate([R_WS.ToQuaternion().wxyz(), R @ p_CS])


def support_heights(config: StabilityConfig) -> np.ndarray:
    """Each wheel's ground height at the start (m): a curb's height, 0
    elsewhere (a pothole's ground gives way later)."""
    heights = np.zeros(len(config.chassis.wheels))
    for feature in config.ground_features:
        if feature.type == "curb":
            heights[feature.wheel - 1] = feature.height
    return heights
