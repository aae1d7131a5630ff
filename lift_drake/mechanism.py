"""A rigid multibody mechanism as data: bodies, joints, dampers, actuation.

(Shipped for the paper's values as ``mechanisms/paper_lift.yaml``.)

It is the one description of the lift: the general-purpose
redundant-coordinate formulation of Section 5 (``lift_drake.models.redundant``)
reads it, and the SDF generator (``lift_drake.sdf_model``) writes the SDF
plant from it. ``paper_mechanism(params)`` writes the paper's lift as
this data, from Table 4 (initial configuration), Table 5 (force elements)
and Table 6 (kinematic pairs); ``mechanisms/paper_lift.yaml`` is its YAML for
the paper's values, and ``load_mechanism`` reads any such file.

Body numbers follow the paper: 1-9 are the bodies, 0 the ground.
"""

import math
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
    """Where the control force acts (eqs. 134-136): F_c times ``direction``
    (global) at local point ``point`` of ``body``."""

    body: int = 1
    point: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    direction: list[float] = field(default_factory=lambda: [1.0, 0.0, 0.0])


@dataclass
class Mechanism:
    """Bodies 1..N (list order), joints, dampers, actuation and gravity."""

    bodies: list[Body] = field(default_factory=list)
    joints: list[Joint] = field(default_factory=list)
    dampers: list[Damper] = field(default_factory=list)
    actuation: Actuation = field(default_factory=Actuation)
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
        if not 1 <= self.actuation.body <= n:
            raise LiftParameterError(
                f"mechanism.actuation.body = {self.actuation.body!r} is "
                f"invalid: must be a body number 1..{n}")
        return self


def paper_mechanism(params: LiftParameters,
                    height: float | None = None) -> Mechanism:
    """The paper's lift: Table 4 (bodies), Table 5 (dampers), Table 6
    (joints), body 6 actuated along +X. Roller moments: see
    ``parameters.Inertia``.

    ``height``: the platform height of the initial configuration; Table 4
    with h_0 replaced by it (None: h_0 itself).
    """
    params.validate()
    if params.actuator.type != "roller":
        raise LiftParameterError(
            f"actuator.type = {params.actuator.type!r} is not built yet by "
            "the 3D mechanism (the paper's roller force): the minimal model "
            "takes a cylinder")
    if params.stages != 1:
        raise LiftParameterError(
            f"geometry.stages = {params.stages} is not built yet by the 3D "
            "mechanism (one stage, Tables 4-6): the minimal model takes any "
            "number of stages")
    g, i = params.geometry, params.inertia
    L, L5, W5, W = params.L, g.platform_length, g.platform_width, \
        g.platform_width
    h0 = params.physical.initial_height if height is None else height
    th0 = params.theta_of_height(h0, "height")
    s0 = L * math.cos(th0)
    hp = math.pi / 2
    bar = dict(mass=i.bar_mass, moments=list(i.bar_moments))
    roller = dict(mass=i.roller_mass, moments=list(i.roller_moments))
    bodies = [
        Body("front_left_bar", **bar, position=[s0 / 2, 0, h0 / 2],
             euler_xyz=[hp, 0, th0]),
        Body("front_right_bar", **bar, position=[s0 / 2, 0, h0 / 2],
             euler_xyz=[hp, 0, -th0]),
        Body("rear_left_bar", **bar, position=[s0 / 2, W, h0 / 2],
             euler_xyz=[hp, 0, th0]),
        Body("rear_right_bar", **bar, position=[s0 / 2, W, h0 / 2],
             euler_xyz=[hp, 0, -th0]),
        # The load is a mass attached to the platform (Section 5.1).
        Body("platform", mass=i.platform_mass, payload_mass=i.load_mass,
             moments=list(i.platform_moments), position=[L / 2, W / 2, h0],
             euler_xyz=[hp, 0, 0], payload_offset=list(
                 rotation_from_euler([hp, 0, 0]).T
                 @ [params.load.offset_x, params.load.offset_y, 0.0])),
        Body("front_bottom_roller", **roller, position=[s0, 0, 0],
             euler_xyz=[hp, hp, 0]),
        Body("front_top_roller", **roller, position=[s0, 0, h0],
             euler_xyz=[hp, hp, 0]),
        Body("rear_bottom_roller", **roller, position=[s0, W, 0],
             euler_xyz=[hp, hp, 0]),
        Body("rear_top_roller", **roller, position=[s0, W, h0],
             euler_xyz=[hp, hp, 0]),
    ]
    z, x, y = [0, 0, 1], [1, 0, 0], [0, 1, 0]
    o = [0, 0, 0]

    def R(name, bi, ui, vi, bj, uj, vj):
        return Joint(name, "revolute", bi, bj, ui, vi, uj, vj)

    def P(name, bi, ui, vi, bj, uj, vj):
        return Joint(name, "prismatic", bi, bj, ui, vi, uj, vj)

    joints = [  # Table 6
        R("O", 1, [-L / 2, 0, 0], z, 0, o, y),
        R("A", 2, [L / 2, 0, 0], z, 6, o, x),
        P("A_guide", 6, o, z, 0, [L, 0, 0], x),
        R("B", 1, [L / 2, 0, 0], z, 7, o, x),
        P("B_guide", 7, o, z, 5, [L5 / 2, 0, W5 / 2], x),
        R("D", 2, [-L / 2, 0, 0], z, 5, [-L / 2, 0, W5 / 2], z),
        R("E", 1, o, z, 2, o, z),
        R("O'", 3, [-L / 2, 0, 0], z, 0, [0, W, 0], y),
        R("A'", 4, [L / 2, 0, 0], z, 8, o, x),
        P("A'_guide", 8, o, z, 0, [L, W, 0], x),
        R("B'", 3, [L / 2, 0, 0], z, 9, o, x),
        P("B'_guide", 9, o, z, 5, [L5 / 2, 0, -W5 / 2], x),
        R("D'", 4, [-L / 2, 0, 0], z, 5, [-L / 2, 0, -W5 / 2], z),
        R("E'", 3, o, z, 4, o, z),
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
    mechanism = Mechanism(bodies=bodies, joints=joints, dampers=dampers,
                          actuation=Actuation(6, o, x), gravity=params.g)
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
