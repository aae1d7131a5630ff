"""Parameters of the pantograph scissor lift (the paper's Tables 1, 2 and 3).

Every quantity is stored once, in SI units; the quantities the paper derives
from them (m_e, m_w, m_v, sigma_e, theta_0, theta_e, s_0, s_e, eqs. 35, 49, 52,
57 and Section 4.1) are computed properties, never stored twice.

The dataclasses load from and dump to YAML with ``pydrake.common.yaml``::

    params = load_lift_parameters("scenarios/lift_paper.yaml")
    print(dump_lift_parameters(params))

Validation (``LiftParameters.validate()``) raises ``LiftParameterError`` with a
one-line message that names the offending field, its value and the allowed
range.
"""



import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from lift_drake.errors import UserError


class LiftParameterError(UserError):
    """An invalid lift parameter; the message names the field and the range."""


def check_positive(name: str, value) -> None:
    """Raises unless ``value`` is a finite number > 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise LiftParameterError(
            f"{name} = {value!r} is invalid: must be a finite number > 0")
    if not math.isfinite(value) or value <= 0:
        raise LiftParameterError(
            f"{name} = {value!r} is invalid: must be a finite number > 0")


def check_nonnegative(name: str, value) -> None:
    """Raises unless ``value`` is a finite number >= 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value < 0:
        raise LiftParameterError(
            f"{name} = {value!r} is invalid: must be a finite number >= 0")


def _check_moments(name: str, value) -> None:
    """Raises unless ``value`` is three positive principal moments."""
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise LiftParameterError(
            f"{name} = {value!r} is invalid: must be a list of three "
            "principal moments [Ixx, Iyy, Izz], each a finite number > 0")
    for axis, moment in zip("xyz", value):
        check_positive(f"{name}[I{axis}{axis}]", moment)


def check_height(name: str, height, top: float) -> None:
    """Raises unless 0 < ``height`` < ``top`` (a reachable height; top =
    N L for a lift of N stages, ``LiftParameters.top_height``)."""
    if isinstance(height, bool) or not isinstance(height, (int, float)) \
            or not math.isfinite(height) or not 0 < height < top:
        raise LiftParameterError(
            f"{name} = {height!r} m is unreachable: must lie in the open "
            f"interval (0, N L) = (0, {top:g}) m")


def check_angle(name: str, angle) -> None:
    """Raises unless 0 < ``angle`` < pi/2 (the bar angle of an open lift)."""
    if isinstance(angle, bool) or not isinstance(angle, (int, float)) \
            or not math.isfinite(angle) or not 0 < angle < math.pi / 2:
        raise LiftParameterError(
            f"{name} = {angle!r} rad is invalid: must lie in the open "
            f"interval (0, pi/2) = (0, {math.pi / 2:.6f}) rad")


@dataclass
class Geometry:
    """Geometric parameters of Table 1 (metres).

    Body frames are central and principal (Tables 2 and 4): a bar's local x
    runs along its length L_b, its local y across its thickness H_b (in the
    plane of the pantograph) and its local z across its width W_b.
    """

    bar_length: float = 1.2
    """L = L_b: length of each of the four bars (characteristic length)."""
    bar_thickness: float = 0.06
    """H_b: in-plane thickness of a bar."""
    bar_width: float = 0.025
    """W_b: out-of-plane width of a bar."""
    platform_length: float = 1.35
    """L_p: length of the platform along global X."""
    platform_thickness: float = 0.08
    """H = H_p: thickness of the platform (vertical)."""
    platform_width: float = 1.0
    """W = W_p: width of the platform along global Y; also the distance
    between the front (y = 0) and rear (y = W_p) pantographs."""
    roller_diameter: float = 0.04
    """D = D_r: roller diameter."""
    roller_width: float = 0.075
    """W_r: roller width (cylinder length, along global Y)."""
    stages: int = 1
    """N: scissor stages stacked one on the other (the paper's lift: 1).
    Stage k's bars cross at their midpoints between heights (k - 1) h_1
    and k h_1, h_1 = L sin(theta): the platform is at h = N L sin(theta),
    the rollers at s = L cos(theta) as for one stage."""

    def validate(self, prefix: str = "geometry") -> None:
        for f in dataclasses.fields(self):
            if f.name != "stages":
                check_positive(f"{prefix}.{f.name}", getattr(self, f.name))
        if isinstance(self.stages, bool) or not isinstance(
                self.stages, int) or self.stages < 1:
            raise LiftParameterError(
                f"{prefix}.stages = {self.stages!r} is invalid: must be a "
                "whole number >= 1")


@dataclass
class Inertia:
    """Inertial parameters of Table 2 (kg, kg m^2), central principal frames.

    The roller moments are the physically consistent set of a 0.04 m x
    0.075 m steel cylinder (one axial moment 1.482e-4 about its local x, two
    transverse moments 4.213e-4): Table 2 prints two "axial" moments, a typo
    (the two transverse moments of a cylinder are equal; see
    docs/modeling.md). Rollers only translate, so no result depends on it.
    """

    load_mass: float = 2000.0
    """m_l: the load, rigidly attached to the platform."""
    bar_mass: float = 14.148
    """m_b: mass of each bar."""
    bar_moments: list[float] = field(
        default_factory=lambda: [4.981e-3, 1.698, 1.702])
    """[I_xx, I_yy, I_zz] of a bar; I_zz,b is the in-plane moment of eq. 48."""
    platform_mass: float = 848.88
    """m_p: mass of the platform."""
    platform_moments: list[float] = field(
        default_factory=lambda: [71.193, 199.7, 129.4])
    """[I_xx, I_yy, I_zz] of the platform."""
    roller_mass: float = 0.741
    """m_r: mass of each roller."""
    roller_moments: list[float] = field(
        default_factory=lambda: [1.482e-4, 4.213e-4, 4.213e-4])
    """[I_xx (axial), I_yy, I_zz] of a roller (see the class docstring)."""

    def validate(self, prefix: str = "inertia") -> None:
        # An empty platform (no payload) is a case a lift is signed off for.
        check_nonnegative(f"{prefix}.load_mass", self.load_mass)
        for name in ("bar_mass", "platform_mass", "roller_mass"):
            check_positive(f"{prefix}.{name}", getattr(self, name))
        for name in ("bar_moments", "platform_moments", "roller_moments"):
            _check_moments(f"{prefix}.{name}", getattr(self, name))


@dataclass
class Physical:
    """Physical parameters of Table 3: gravity, friction and the motion."""

    gravity: float = 9.807
    """g (m/s^2), along -Z."""
    viscous_damping: float = 100.0
    """sigma (N s/m): linear viscous friction of each of the 4 roller guides
    (Table 5)."""
    initial_height: float = 0.3
    """h_0 (m): platform height of the initial equilibrium."""
    final_height: float = 1.0
    """h_e (m): platform height of the final (target) equilibrium."""

    def validate(self, bar_length: float, prefix: str = "physical") -> None:
        check_positive(f"{prefix}.gravity", self.gravity)
        check_nonnegative(f"{prefix}.viscous_damping", self.viscous_damping)
        check_height(f"{prefix}.initial_height", self.initial_height,
                     bar_length)
        check_height(f"{prefix}.final_height", self.final_height,
                     bar_length)


@dataclass
class Friction:
    """Coulomb friction of each of the 4 roller guides, beside Table 5's
    viscous sigma (``physical.viscous_damping``): a force of magnitude
    ``coulomb`` against the sliding, smoothed as

        f = -coulomb tanh(v / regularization),

    v the roller's speed along its guide. The paper has none (0)."""

    coulomb: float = 0.0
    """F_C (N) per guide: a lift at rest holds while the actuator's force
    is within 4 F_C of eq. (39)'s (the dead band)."""
    regularization: float = 1e-3
    """epsilon (m/s): the speed over which the friction force builds up
    (tanh's width); smaller is closer to dry friction and stiffer."""

    def validate(self, prefix: str = "friction") -> None:
        check_nonnegative(f"{prefix}.coulomb", self.coulomb)
        check_positive(f"{prefix}.regularization", self.regularization)


@dataclass
class LoadPlacement:
    """Where the load's centre of mass sits on the platform: its offset
    from the platform's centre (m), ``offset_x`` along the platform's
    length (global X), ``offset_y`` across it (global Y, toward the rear
    pantograph). The paper's load is centred (0, 0).

    And how the platform tilts under it. The paper's joints are ideal and
    its bars rigid, so the platform only translates, wherever the load
    sits. A real platform tilts toward an eccentric load by the elasticity
    of its bars, pins and deck; ``tilt_stiffness`` lumps that into a
    two-axis elastic mount at the platform's centre between the frame the
    pantographs hold and the deck that carries the platform's mass and the
    load (a roll spring about X, then a pitch spring about Y, each of
    stiffness k_t and damping ratio ``tilt_damping_ratio``), so that at
    rest the deck tilts by about m_l g e / k_t toward the load's offset e.
    Modeled by the SAP and the continuous plants; the minimal and the
    redundant models weld the load to a rigid platform and refuse a finite
    k_t."""

    offset_x: float = 0.0
    offset_y: float = 0.0
    tilt_stiffness: float = math.inf
    """k_t (N m/rad), about each horizontal axis; inf (the paper's): the
    load welded to a rigid platform."""
    tilt_damping_ratio: float = 0.05
    """zeta of each mount axis (structural damping is a few per cent): the
    damping constant 2 zeta sqrt(k_t I) with I the deck's and the load's
    moment of inertia about the axis, set in the context with the load
    mass."""

    def validate(self, geometry, prefix: str = "load") -> None:
        k = self.tilt_stiffness
        if isinstance(k, bool) or not isinstance(k, (int, float)) \
                or not k > 0:
            raise LiftParameterError(
                f"{prefix}.tilt_stiffness = {k!r} is invalid: must be a "
                "number > 0 (N m/rad; inf: a rigid platform)")
        check_nonnegative(f"{prefix}.tilt_damping_ratio",
                          self.tilt_damping_ratio)
        for name, half in (("offset_x", geometry.platform_length / 2),
                           ("offset_y", geometry.platform_width / 2)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(
                    value, (int, float)) or not abs(value) <= half:
                raise LiftParameterError(
                    f"{prefix}.{name} = {value!r} is invalid: must lie on the "
                    f"platform, within +-{half:g} m of its centre")

    @property
    def is_centred(self) -> bool:
        return self.offset_x == 0 and self.offset_y == 0

    @property
    def is_rigid(self) -> bool:
        """The load welded to the platform (``tilt_stiffness`` inf)."""
        return self.tilt_stiffness == math.inf


MAX_MOUNT_TILT = 0.1
"""rad: the largest static tilt of a compliant load mount
(``LoadPlacement.tilt_stiffness``): it lumps small elastic deflections of
the bars, pins and deck; 0.1 rad (5.7 degrees) is far beyond any a
platform is built to (a few mrad), and beyond it the mount's springs
would have to hold a load that slides off."""


ACTUATOR_TYPES = ("roller", "cylinder")


@dataclass
class Actuation:
    """What drives the lift (``lift.actuator``).

    ``roller`` (the paper's): a horizontal force on the bottom roller A, the
    actuated coordinate s = L cos(theta). ``cylinder``: a linear actuator
    pinned between the ground at G = ``base_pin`` (x_G, z_G) and the bar
    OB of the first stage at distance d = ``bar_pin_distance`` from O, in
    the pantographs' plane (the total force F, positive extending it): the
    actuated coordinate is its length l(theta) = |P(theta) - G|, P = d
    (cos theta, sin theta). A cylinder must lengthen as the lift rises
    (dl/dtheta > 0) and stay within [closed_length, open_length] over the
    heights h_0 .. h_e."""

    type: str = "roller"
    base_pin: list[float] = field(default_factory=lambda: [0.0, 0.0])
    """(x_G, z_G) (m), cylinder only."""
    bar_pin_distance: float = 0.0
    """d (m) from O along bar OB, in (0, L]; cylinder only."""
    closed_length: float = 0.0
    """m: the cylinder's shortest pin-to-pin length."""
    open_length: float = 0.0
    """m: its longest."""

    def validate(self, bar_length: float, prefix: str = "actuator") -> None:
        from lift_drake.errors import check_choice

        check_choice(f"{prefix}.type", self.type, ACTUATOR_TYPES)
        if self.type == "roller":
            return
        if len(self.base_pin) != 2 or not all(
                isinstance(v, (int, float)) and math.isfinite(v)
                for v in self.base_pin):
            raise LiftParameterError(
                f"{prefix}.base_pin = {self.base_pin!r} is invalid: must be "
                "[x_G, z_G], two finite numbers (m)")
        if not 0 < self.bar_pin_distance <= bar_length:
            raise LiftParameterError(
                f"{prefix}.bar_pin_distance = {self.bar_pin_distance!r} is "
                f"invalid: must lie in (0, L] = (0, {bar_length:g}] m")
        check_positive(f"{prefix}.closed_length", self.closed_length)
        if not self.open_length > self.closed_length:
            raise LiftParameterError(
                f"{prefix}.open_length = {self.open_length!r} is invalid: "
                f"must exceed closed_length = {self.closed_length!r} m")

    def kinematics(self, params, theta, cos=np.cos, sin=np.sin):
        """(q, dq/dtheta) of the actuated coordinate at ``theta`` (any
        scalar type given its cos and sin): (s, -L sin) for the roller,
        (l, (P - G) . dP/dtheta / l) for the cylinder."""
        c, s = cos(theta), sin(theta)
        if self.type == "roller":
            return params.L * c, -params.L * s
        vx, vz = self.pin_offset(theta, cos, sin)
        length = (vx * vx + vz * vz) ** 0.5
        return length, self.bar_pin_distance * (-vx * s + vz * c) / length

    def pin_offset(self, theta, cos=np.cos, sin=np.sin):
        """(x, z) of P - G, the cylinder's line from its ground pin to
        its bar pin P = d (cos theta, sin theta) (arrays of angles give
        arrays)."""
        d, (x_G, z_G) = self.bar_pin_distance, self.base_pin
        return d * cos(theta) - x_G, d * sin(theta) - z_G

    @property
    def symbol(self) -> str:
        """The actuated coordinate's name: s (the roller's position) or l
        (the cylinder's length)."""
        return "s" if self.type == "roller" else "l"

    @property
    def extension_sign(self) -> float:
        """sigma: how a drive's extension x follows the actuated coordinate
        q (dx = sigma dq) and its push acts on it (F_c = sigma F): +1 for
        the cylinder (its length grows as it extends), -1 for the paper's
        roller (a drive that raises the lift pulls roller A toward O, -X,
        the sign of eq. 39's force)."""
        return -1.0 if self.type == "roller" else 1.0

    def jacobian_rate(self, params, theta: float) -> float:
        """d^2 q / dtheta^2 at ``theta`` (float): -L cos for the roller;
        for the cylinder (d^2 - (P - G) . P - J^2) / l."""
        if self.type == "roller":
            return -params.L * math.cos(theta)
        length, J = self.kinematics(params, theta)
        d = self.bar_pin_distance
        P = d * np.array([math.cos(theta), math.sin(theta)])
        line = np.array(self.pin_offset(theta, math.cos, math.sin))
        return float((d**2 - line @ P - J**2) / length)


@dataclass
class Control:
    """Controller parameters of Table 3 (and Table 10).

    The feedback gains are designed from the desired natural frequency and
    damping ratio of the closed loop linearized at theta_e (eqs. 72-75) unless
    they are given explicitly, as the tuned cases of Table 10 do.
    """

    actuation_time: float = 2.5
    """T_a (s): duration of the smoothstep feedforward, eqs. (61)-(62)."""
    natural_frequency: float = 5.0
    """f_n,d (Hz): desired natural frequency of the linearized loop, eq. (74)."""
    damping_ratio: float = 2.0
    """xi_d: desired damping ratio of the linearized loop, eq. (75)."""
    proportional_gain: typing.Optional[float] = None
    """k_c (N/m) of eq. (63); None designs it with eqs. (72), (74)."""
    derivative_gain: typing.Optional[float] = None
    """sigma_c (N s/m) of eq. (63); None designs it with eqs. (73), (75)."""

    def validate(self, prefix: str = "control") -> None:
        for name in ("actuation_time", "natural_frequency", "damping_ratio"):
            check_positive(f"{prefix}.{name}", getattr(self, name))
        for name in ("proportional_gain", "derivative_gain"):
            value = getattr(self, name)
            if value is not None:
                check_nonnegative(f"{prefix}.{name}", value)


@dataclass
class LiftParameters:
    """All the parameters of the paper (Tables 1-3), with the derived ones.

    The defaults are the paper's values.
    """

    geometry: Geometry = field(default_factory=Geometry)
    inertia: Inertia = field(default_factory=Inertia)
    physical: Physical = field(default_factory=Physical)
    control: Control = field(default_factory=Control)
    friction: Friction = field(default_factory=Friction)
    """Coulomb friction on the roller guides (none in the paper)."""
    load: LoadPlacement = field(default_factory=LoadPlacement)
    """The load's place on the platform (centred in the paper)."""
    actuator: Actuation = field(default_factory=Actuation)
    """The paper's roller force, or a cylinder."""

    def __post_init__(self):
        self.validate()

    def validate(self) -> "LiftParameters":
        """Raises LiftParameterError naming the first invalid field."""
        self.geometry.validate()
        self.inertia.validate()
        self.physical.validate(self.top_height)
        self.control.validate()
        self.friction.validate()
        self.load.validate(self.geometry)
        self._check_mount()
        self.actuator.validate(self.L)
        if self.actuator.type == "cylinder":
            self._check_cylinder()
        return self

    def _check_mount(self) -> None:
        """A compliant load mount stiff enough to hold its load: the
        deck's static tilt about each axis, the root of k_t phi = m_l g e
        cos(phi) (e the load's offset across that axis), at most
        MAX_MOUNT_TILT; a softer mount tips the deck over (the rest
        state's Newton iteration found no root)."""
        load = self.load
        if load.is_rigid:
            return
        weight = self.inertia.load_mass * self.g
        needed = weight * max(abs(load.offset_x), abs(load.offset_y)) \
            * math.cos(MAX_MOUNT_TILT) / MAX_MOUNT_TILT
        if load.tilt_stiffness < needed:
            raise LiftParameterError(
                f"load.tilt_stiffness = {load.tilt_stiffness:g} N m/rad is "
                f"too soft to hold the load: {self.inertia.load_mass:g} kg "
                f"at ({load.offset_x:g}, {load.offset_y:g}) m off centre "
                f"would tilt the deck by more than {MAX_MOUNT_TILT:g} rad; "
                f"the mount holds it from k_t = {needed:.4g} N m/rad")

    def _check_cylinder(self) -> None:
        """dl/dtheta > 0 and closed <= l <= open from h_0 to h_e."""
        a = self.actuator
        heights = (self.physical.initial_height, self.physical.final_height)
        thetas = np.linspace(*sorted(math.asin(h / self.top_height)
                                     for h in heights), 201)
        lengths, rates = np.array([a.kinematics(self, t) for t in thetas]).T
        if not np.all(rates > 0):
            worst = thetas[np.argmin(rates)]
            raise LiftParameterError(
                f"actuator mounting is invalid: the cylinder shortens as the "
                f"lift rises (dl/dtheta = {rates.min():.4g} m/rad at theta = "
                f"{worst:.4f} rad): move base_pin or bar_pin_distance so that "
                "dl/dtheta > 0 from h_0 to h_e")
        for bound, value, ok in (
                ("closed_length", lengths.min(),
                 lengths.min() >= a.closed_length),
                ("open_length", lengths.max(),
                 lengths.max() <= a.open_length)):
            if not ok:
                raise LiftParameterError(
                    f"actuator.{bound} = {getattr(a, bound)!r} m is invalid: "
                    f"the stroke from h_0 to h_e needs l from "
                    f"{lengths.min():.4g} to {lengths.max():.4g} m, which "
                    f"must lie within [closed_length, open_length]")

    def actuator_position(self, theta: float) -> float:
        """q(theta): s for the roller, l for the cylinder (m)."""
        return float(self.actuator.kinematics(self, theta)[0])

    def actuator_state(self, theta, theta_dot) -> np.ndarray:
        """[q, q'] of the actuated coordinate at (theta, theta'), rigid
        kinematics (arrays of angles give arrays: columns)."""
        q, rate = self.actuator.kinematics(self, theta)
        return np.stack([q, rate * theta_dot], axis=-1)

    @property
    def actuator_initial(self) -> float:
        """q_0: the actuated coordinate at h_0 (s_0 for the roller)."""
        return self.actuator_position(self.theta_0)

    @property
    def actuator_final(self) -> float:
        """q_e: the actuated coordinate at h_e (s_e for the roller)."""
        return self.actuator_position(self.theta_e)

    # Shorthands of the paper's symbols.
    @property
    def L(self) -> float:
        """L = L_b (m)."""
        return self.geometry.bar_length

    @property
    def g(self) -> float:
        return self.physical.gravity

    @property
    def stages(self) -> int:
        """N, the number of scissor stages."""
        return self.geometry.stages

    @property
    def top_height(self) -> float:
        """N L (m): the height the platform approaches fully open."""
        return self.stages * self.L

    def lumped_masses(self, load_mass=None):
        """(m_w, m_e, m_v) of eqs. (49), (35), (57) for ``load_mass`` (any
        scalar type: float, AutoDiffXd, Expression; None: the load of
        Table 2), for N stages: with the potential energy U = m_e g L
        sin(theta) and the equivalent inertia I_e = A cos^2 + B sin^2 + C
        (``models.minimal.equivalent_inertia``), m_v = (B - A) / (2 L^2)
        so that dI_e/dtheta = 2 m_v L^2 sin(2 theta) (eq. 57's role). N = 1
        gives the paper's m_e = m_w + 2 m_b + 2 m_r, m_v = m_r - m_w / 2."""
        i, N = self.inertia, self.stages
        load = i.load_mass if load_mass is None else load_mass
        m_w = i.platform_mass + load                                  # (49)
        # Platform at N h_1, the stage-k bars' centres at (k - 1/2) h_1
        # (sum: N^2 / 2 per bar, 4 bars a stage), rollers: 2 at the top.
        m_e = N * m_w + 2 * N**2 * i.bar_mass + 2 * N * i.roller_mass  # (35)
        m_v = 0.5 * (N * i.bar_mass + 4 * i.roller_mass - N**2 * m_w
                     - N * (4 * N**2 - 1) / 3 * i.bar_mass
                     - 2 * N**2 * i.roller_mass)                      # (57)
        return m_w, m_e, m_v

    @property
    def m_w(self) -> float:
        """m_w = m_p + m_l, eq. (49)."""
        return self.lumped_masses()[0]

    @property
    def m_e(self) -> float:
        """m_e = m_p + m_l + 2 m_b + 2 m_r, eq. (35)."""
        return self.lumped_masses()[1]

    @property
    def m_v(self) -> float:
        """m_v = m_r - m_w / 2, eq. (57)."""
        return self.lumped_masses()[2]

    @property
    def sigma_e(self) -> float:
        """sigma_e = 4 sigma, eq. (52)."""
        return 4.0 * self.physical.viscous_damping

    @property
    def bar_Izz(self) -> float:
        """I_zz,b: the in-plane moment of a bar (eq. 48)."""
        return self.inertia.bar_moments[2]

    def theta_of_height(self, height: float, name: str = "height") -> float:
        """theta = asin(h / (N L)), Section 4.1 (N = 1); raises for h
        outside (0, N L)."""
        check_height(name, height, self.top_height)
        return math.asin(height / self.top_height)

    def height_of(self, theta):
        """h = N L sin(theta) (any scalar type with a sin)."""
        import numpy as np

        return self.top_height * np.sin(theta)

    @property
    def theta_0(self) -> float:
        """theta_0 (rad), Table 3."""
        return self.theta_of_height(self.physical.initial_height,
                                    "physical.initial_height")

    @property
    def theta_e(self) -> float:
        """theta_e (rad), Table 3."""
        return self.theta_of_height(self.physical.final_height,
                                    "physical.final_height")

    @property
    def s_0(self) -> float:
        """s_0 = L cos(theta_0) (m), Table 3."""
        return self.L * math.cos(self.theta_0)

    @property
    def s_e(self) -> float:
        """s_e = L cos(theta_e) (m), Table 3."""
        return self.L * math.cos(self.theta_e)


def load_lift_parameters(filename: str | Path) -> LiftParameters:
    """Loads (and validates) LiftParameters from a YAML file; fields absent
    from the file keep the paper's values."""
    from lift_drake.io import load_yaml_typed

    return load_yaml_typed(LiftParameters, filename).validate()


def dump_lift_parameters(params: LiftParameters,
                         filename: str | Path | None = None) -> str:
    """Returns the YAML text of ``params``; also writes it when a filename
    is given (atomically: a temporary file renamed into place)."""
    from lift_drake.io import write_text_atomic

    text = yaml_dump_typed(params)
    if filename is not None:
        write_text_atomic(filename, text)
    return text
