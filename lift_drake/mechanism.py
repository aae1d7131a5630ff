"""A rigid multibody mechanism as data: bodies, joints, dampers, actuation.

(Shipped for the paper's values as ``mechanisms/paper_lift.yaml``.)

It is the one description of the lift: the general-purpose
redundant-coordinate formulation of Section 5 (``lift_drake.models.redundant``)
reads it, and the SDF generator (``lift_drake.sdf_model``) writes the SDF
plant from it. ``lift_mechanism(params)`` writes any lift of the
parameters (N stages, roller or cylinder) as this data, for one stage and
the roller the paper's: Table 4 (initial configuration), Table 5 (force
elements) and Table 6 (kinematic pairs); ``mechanisms/paper_lift.yaml`` is
its YAML for the paper's values, and ``load_mechanism`` reads any such file.

Body numbers follow the paper: 1-9 are its bodies, 0 the ground; the bars
of stages 2..N come after them.
"""

import math
import typing
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from lift_drake.io import load_yaml_typed, write_text_atomic
from lift_drake.parameters import (LiftParameterError, LiftParameters,
                                   check_nonnegative, check_positive)
from lift_drake.rotations import joint_triad, rotation_from_euler

JOINT_TYPES = ("revolute", "prismatic")


@dataclass
class Body:
    """A rigid body with a central, principal frame (Tables 2 and 4)."""

    name: str = ""
    mass: float = 1.0
    moments: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    """Principal moments [I_xx, I_yy, I_zz] about the centroid (eq. 127)."""
    position: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Initial centroid R_i,0 (Table 4)."""
    euler_xyz: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Initial Euler angles (alpha, beta, gamma) of the X-Y-Z sequence,
    eqs. (87)-(91) (Table 4)."""
    payload_mass: float = 0.0
    """A point mass rigidly attached to the body (the lift's load on the
    platform, Section 5.1), at the centroid unless ``payload_offset`` says
    otherwise: it adds to the inertia and the weight. The SDF writes it as
    a welded link."""
    payload_offset: list[float] = field(
        default_factory=lambda: [0.0, 0.0, 0.0])
    """Where the payload sits in the body's frame, from the centroid (m);
    off the centroid it also couples the body's rotation."""

    @property
    def total_mass(self) -> float:
        return self.mass + self.payload_mass


@dataclass
class Joint:
    """A kinematic pair of Table 6 (eqs. 141-151)."""

    name: str = ""
    type: str = "revolute"
    """'revolute' (eq. 149) or 'prismatic' (eq. 150)."""
    body_i: int = 1
    body_j: int = 0
    """Body numbers; 0 is the ground."""
    u_i: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    v_i: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    u_j: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    v_j: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    """Local joint points u and axes v of bodies i and j (Table 6)."""
    w_coefficients: list[float] = field(
        default_factory=lambda: [1.0, 0.0, 0.0, 1.0])
    """Prismatic only: (a_i, b_i, a_j, b_j) of eq. (151),
    w = a v_2 + b v_3; the two w must not be parallel."""


@dataclass
class Damper:
    """A linear viscous force element of Table 5 (eqs. 116-124)."""

    body_i: int = 1
    body_j: int = 0
    u_i: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    u_j: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    damping: float = 0.0
    """sigma (N s/m)."""
    coulomb: float = 0.0
    """F_C (N): Coulomb friction along the element, -F_C tanh(d' / eps)
    with d' the rate of its length (``parameters.Friction``)."""
    regularization: float = 1e-3
    """eps (m/s) of the Coulomb term."""


@dataclass
class Actuation:
    """Where a share of the control force acts (eqs. 134-136): ``share``
    F_c at local point ``point`` of ``body``, along the global
    ``direction`` or, when ``anchor`` is given, along P - anchor (a
    massless cylinder pinned to the ground at ``anchor``: a two-force
    member, its force along its own line)."""

    body: int = 1
    point: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    direction: list[float] = field(default_factory=lambda: [1.0, 0.0, 0.0])
    anchor: typing.Optional[list[float]] = None
    """A ground point G (global, m): the force acts along P - G; None: along
    ``direction``."""
    share: float = 1.0
    """The fraction of F_c applied here (e.g. 0.5 on each pantograph)."""


@dataclass
class Mechanism:
    """Bodies 1..N (list order), joints, dampers, actuators and gravity."""

    bodies: list[Body] = field(default_factory=list)
    joints: list[Joint] = field(default_factory=list)
    dampers: list[Damper] = field(default_factory=list)
    actuators: list[Actuation] = field(
        default_factory=lambda: [Actuation()])
    """Where the control force acts; the shares add to 1 for one force."""
    gravity: float = 9.807
    """g (m/s^2) along -Z (eqs. 110-114)."""

    def validate(self) -> "Mechanism":
        n = len(self.bodies)
        if n == 0:
            raise LiftParameterError("mechanism.bodies is empty: must list "
                                     "at least one body")
        for k, body in enumerate(self.bodies, 1):
            check_positive(f"mechanism.bodies[{k}].mass", body.mass)
            check_nonnegative(f"mechanism.bodies[{k}].payload_mass",
                              body.payload_mass)
            if len(body.moments) != 3 or not all(
                    math.isfinite(m) and m > 0 for m in body.moments):
                raise LiftParameterError(
                    f"mechanism.bodies[{k}].moments = {body.moments!r} is "
                    "invalid: must be three finite numbers > 0")
        for k, joint in enumerate(self.joints, 1):
            if joint.type not in JOINT_TYPES:
                raise LiftParameterError(
                    f"mechanism.joints[{k}].type = {joint.type!r} is "
                    f"invalid: must be one of {', '.join(JOINT_TYPES)}")
            for side in ("body_i", "body_j"):
                index = getattr(joint, side)
                if not 0 <= index <= n:
                    raise LiftParameterError(
                        f"mechanism.joints[{k}].{side} = {index!r} is "
                        f"invalid: must be a body number 0..{n}")
        if not self.actuators:
            raise LiftParameterError("mechanism.actuators is empty: must "
                                     "list where the control force acts")
        for k, actuator in enumerate(self.actuators, 1):
            if not 1 <= actuator.body <= n:
                raise LiftParameterError(
                    f"mechanism.actuators[{k}].body = {actuator.body!r} is "
                    f"invalid: must be a body number 1..{n}")
            check_positive(f"mechanism.actuators[{k}].share",
                           actuator.share)
        return self

    def body_number(self, name: str) -> int:
        """The number (1..N) of the body called ``name``."""
        for k, body in enumerate(self.bodies, 1):
            if body.name == name:
                return k
        raise LiftParameterError(
            f"body {name!r} is not in the mechanism: its bodies are "
            + ", ".join(b.name for b in self.bodies))


def bar_name(side: str, bar: str, stage: int) -> str:
    """The name of a bar: ``side`` front|rear, ``bar`` left (a_k, from O's
    side up to B's) or right (b_k, from A's side up to D's), stage k: the
    paper's names for stage 1, ``_k`` appended above it."""
    return f"{side}_{bar}_bar" + ("" if stage == 1 else f"_{stage}")


def stage_joint_name(letter: str, stage: int, rear: bool) -> str:
    """Joint names of stage k: ``E`` (the scissor pivot; the paper's name
    for k = 1, ``E2``, ``E3`` ... above), ``C`` (k: top of a_k to the bottom
    of b_k+1, at x = s) and ``F`` (k: top of b_k to the bottom of a_k+1,
    at x = 0); a prime for the rear pantograph."""
    name = letter if (letter == "E" and stage == 1) else f"{letter}{stage}"
    return name + ("'" if rear else "")


def lift_mechanism(params: LiftParameters,
                   height: float | None = None) -> Mechanism:
    """The lift of ``params`` as a Mechanism: for one stage and the roller
    actuator the paper's, Table 4 (bodies), Table 5 (dampers), Table 6
    (joints), body 6 actuated along +X.

    N stages (``geometry.stages``): stage k's bars a_k ("left") and b_k
    ("right") cross at their centres E_k = (s/2, (k - 1/2) h_1); a_k runs
    from (0, (k-1) h_1) to (s, k h_1), b_k from (s, (k-1) h_1) to
    (0, k h_1), h_1 = L sin(theta), s = L cos(theta); the top of a_k is
    pinned to the bottom of b_k+1 (joint C_k), the top of b_k to the bottom
    of a_k+1 (F_k). O, A (roller) stay on stage 1; B (roller) and D
    (platform) move to stage N. Bodies 1-9 keep the paper's numbers; the
    bars of stages 2..N follow (front left, front right, rear left, rear
    right per stage), and their joints follow Table 6's 14.

    Cylinder (``actuator.type``): half the force on each pantograph's
    first bar a_1 at P, d from O, along P - G (``Actuation.anchor``).

    ``height``: the platform height of the configuration (None: h_0).
    Roller moments: see ``parameters.Inertia``.
    """
    params.validate()
    g, i = params.geometry, params.inertia
    N = params.stages
    L, L5, W5, W = params.L, g.platform_length, g.platform_width, \
        g.platform_width
    h = params.physical.initial_height if height is None else height
    th = params.theta_of_height(h, "height")
    s, h1 = L * math.cos(th), L * math.sin(th)
    hp = math.pi / 2
    bar = dict(mass=i.bar_mass, moments=list(i.bar_moments))
    roller = dict(mass=i.roller_mass, moments=list(i.roller_moments))

    def bars(stage):
        z = (stage - 0.5) * h1
        return [Body(bar_name(side, kind, stage), **bar,
                     position=[s / 2, y, z], euler_xyz=[hp, 0, sign * th])
                for side, y in (("front", 0.0), ("rear", W))
                for kind, sign in (("left", 1), ("right", -1))]

    bodies = bars(1) + [
        # The load is a mass attached to the platform (Section 5.1).
        Body("platform", mass=i.platform_mass, payload_mass=i.load_mass,
             moments=list(i.platform_moments), position=[L / 2, W / 2, h],
             euler_xyz=[hp, 0, 0], payload_offset=list(
                 rotation_from_euler([hp, 0, 0]).T
                 @ [params.load.offset_x, params.load.offset_y, 0.0])),
        Body("front_bottom_roller", **roller, position=[s, 0, 0],
             euler_xyz=[hp, hp, 0]),
        Body("front_top_roller", **roller, position=[s, 0, h],
             euler_xyz=[hp, hp, 0]),
        Body("rear_bottom_roller", **roller, position=[s, W, 0],
             euler_xyz=[hp, hp, 0]),
        Body("rear_top_roller", **roller, position=[s, W, h],
             euler_xyz=[hp, hp, 0]),
    ]
    for stage in range(2, N + 1):
        bodies += bars(stage)

    number = Mechanism(bodies=bodies).body_number

    z, x, y = [0, 0, 1], [1, 0, 0], [0, 1, 0]
    o = [0, 0, 0]
    top, bottom = [L / 2, 0, 0], [-L / 2, 0, 0]

    def R(name, bi, ui, vi, bj, uj, vj):
        return Joint(name, "revolute", bi, bj, ui, vi, uj, vj)

    def P(name, bi, ui, vi, bj, uj, vj):
        return Joint(name, "prismatic", bi, bj, ui, vi, uj, vj)

    joints = []
    for side, prime, yy, zz in (("front", "", 0.0, W5 / 2),
                                ("rear", "'", W, -W5 / 2)):
        a1, b1 = number(bar_name(side, "left", 1)), \
            number(bar_name(side, "right", 1))
        aN, bN = number(bar_name(side, "left", N)), \
            number(bar_name(side, "right", N))
        bottom_roller, top_roller = number(f"{side}_bottom_roller"), \
            number(f"{side}_top_roller")
        joints += [  # Table 6
            R("O" + prime, a1, bottom, z, 0, [0, yy, 0], y),
            R("A" + prime, b1, top, z, bottom_roller, o, x),
            P(f"A{prime}_guide", bottom_roller, o, z, 0, [L, yy, 0], x),
            R("B" + prime, aN, top, z, top_roller, o, x),
            P(f"B{prime}_guide", top_roller, o, z, 5, [L5 / 2, 0, zz], x),
            R("D" + prime, bN, bottom, z, 5, [-L / 2, 0, zz], z),
            R("E" + prime, a1, o, z, b1, o, z),
        ]
    for stage in range(2, N + 1):
        for side, rear in (("front", False), ("rear", True)):
            a, b = number(bar_name(side, "left", stage)), \
                number(bar_name(side, "right", stage))
            a_low, b_low = number(bar_name(side, "left", stage - 1)), \
                number(bar_name(side, "right", stage - 1))
            joints += [
                R(stage_joint_name("E", stage, rear), a, o, z, b, o, z),
                R(stage_joint_name("C", stage - 1, rear), a_low, top, z,
                  b, top, z),
                R(stage_joint_name("F", stage - 1, rear), b_low, bottom, z,
                  a, bottom, z),
            ]
    sigma = params.physical.viscous_damping
    dry = dict(coulomb=params.friction.coulomb,
               regularization=params.friction.regularization)
    dampers = [  # Table 5, with the guides' Coulomb friction
        Damper(6, 0, o, [L, 0, 0], sigma, **dry),
        Damper(7, 5, o, [L5 / 2, 0, W5 / 2], sigma, **dry),
        Damper(8, 0, o, [L, W, 0], sigma, **dry),
        Damper(9, 5, o, [L5 / 2, 0, -W5 / 2], sigma, **dry),
    ]
    actuator = params.actuator
    if actuator.type == "roller":
        actuators = [Actuation(6, o, x)]
    else:
        x_G, z_G = actuator.base_pin
        pin = [actuator.bar_pin_distance - L / 2, 0.0, 0.0]
        actuators = [Actuation(number(bar_name(side, "left", 1)), pin,
                               anchor=[x_G, yy, z_G], share=0.5)
                     for side, yy in (("front", 0.0), ("rear", W))]
    mechanism = Mechanism(bodies=bodies, joints=joints, dampers=dampers,
                          actuators=actuators, gravity=params.g)
    _choose_w_coefficients(mechanism)
    return mechanism.validate()


def _choose_w_coefficients(mechanism: Mechanism) -> None:
    """For each prismatic joint keep w_i = v_2,i and pick w_j in the plane
    of v_2,j, v_3,j orthogonal to w_i at the initial configuration (c_0 = 0),
    where w_i . w_j is most sensitive to a rotation about the axis."""
    def world_triad(body_number, v):
        triad = joint_triad(np.array(v, float))
        if body_number == 0:
            return triad
        body = mechanism.bodies[body_number - 1]
        return rotation_from_euler(body.euler_xyz) @ triad

    for joint in mechanism.joints:
        if joint.type != "prismatic":
            continue
        t_i = world_triad(joint.body_i, joint.v_i)
        t_j = world_triad(joint.body_j, joint.v_j)
        w_i = t_i[:, 1]
        a_j, b_j = -float(w_i @ t_j[:, 2]), float(w_i @ t_j[:, 1])
        norm = math.hypot(a_j, b_j)
        joint.w_coefficients = [1.0, 0.0, *(
            0.0 if abs(c) < 1e-12 else c for c in (a_j / norm, b_j / norm))]


def load_mechanism(filename) -> Mechanism:
    """Reads a Mechanism YAML file (one-line errors, validated)."""
    return load_yaml_typed(Mechanism, filename).validate()


def dump_mechanism(mechanism: Mechanism, filename=None) -> str:
    text = yaml_dump_typed(mechanism)
    if filename is not None:
        write_text_atomic(filename, text)
    return text
