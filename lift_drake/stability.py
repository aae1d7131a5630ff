"""Static stability of the lift on its chassis: wheel reactions, tipping
moments and the allowed platform load (``lift-drake stability``).

The machine stands on the wheels of its chassis (``ChassisConfig``) on
ground sloped by ``slope_longitudinal`` (rising toward +x) and
``slope_lateral`` (rising toward +y). Everything is written in the
contact frame C: its origin on the ground under the stack's pivot O, z
along the ground's normal; the stack's base (its frame S, O at the
origin) stands ``deck_height`` above it. Gravity in C is R^T (0, 0, -g),
R = R_y(-alpha) R_x(beta); a horizontal direction phi of the world is
R^T (cos phi, sin phi, 0).

**Loads** (``StabilityConfig``; the defaults are illustrative: the values
that apply come from the standard a machine is certified to, EN 280-1 /
ISO 16368, ANSI A92.20, CSA B354.6, and are the user's to set):

* the weights of the stack's bodies at the height (``lift_mechanism``:
  bars, rollers, platform, Table 4 poses at any N), of the chassis, and
  the rated load (``lift.inertia.load_mass``) times ``overload_factor``
  at each of ``placements`` on the platform;
* wind at ``wind.speed``: the pressure q = rho v^2 / 2 (about 98 N/m^2 at
  12.5 m/s, the design wind EN 280 and ANSI/CSA name), times the force
  coefficient, on the platform's projected area (rails, persons:
  ``wind.platform_area``, at half the rail height above the platform) and
  on the stack's envelope (span x height seen from the wind, times its
  solidity ratio, at its mid-height), in ``directions`` horizontal
  directions;
* a manual force ``manual_force`` at rail height, in the same direction.

**Wheel reactions**: each wheel a vertical spring of the tyre's stiffness
k at its contact point (x_i, y_i); the chassis rigid, so the deflections
are a plane, N_i = k_i (w + a y_i + b x_i), with (w, a, b) from the three
equations of equilibrium normal to the ground (the force along z and the
moments about x and y; the horizontal forces reach the ground by
friction, which moves no normal reaction). For three wheels this is the
statics itself; for more, the tyres' stiffness decides the split. A
negative N_i is a wheel that would have to pull: it lifts off (reported;
the linear tyre law is then no longer the machine's).

**Tipping lines** are the edges of the support polygon (the convex hull
of the contact points). About each, every load's moment e . ((p - a) x f)
(e along the edge, counter-clockwise, a on it) tips the machine outward
when positive: the overturning moment is the sum of the positive ones,
the stabilizing moment of the negative ones, and the margin their ratio
(>= 1: it stands, as the standards' stability calculation asks). The
allowed platform load at a height is the largest rated load whose margin
is ``required_margin`` on every tipping line, at every placement and
direction (moments are linear in the load: a closed form per line).

With ``on_wheels`` the SAP plant stands the lift on this chassis for its
dynamic runs (``lift_drake.chassis``), carrying the wind and the manual
force toward ``wind_direction`` (``horizontal_loads``); the cutouts of
``load_cutout`` and ``tilt_cutout`` act in runs (``lift_drake.interlocks``).
"""

import csv
import functools
import io
import json
import math
import typing
from dataclasses import dataclass, field

import numpy as np

from lift_drake.errors import UserError
from lift_drake.parameters import check_nonnegative, check_positive

MAX_CASES = 1_000_000
"""The most cases (heights x placements x directions) one analysis may
have."""


def _check_points(name: str, points, size: int) -> None:
    if not isinstance(points, list) or not points:
        raise UserError(f"{name} = {points!r} is invalid: must be a "
                        f"non-empty list of [{', '.join('xyz'[:size])}] "
                        "points (m)")
    for k, point in enumerate(points):
        if (not isinstance(point, (list, tuple)) or len(point) != size
                or not all(isinstance(v, (int, float)) and math.isfinite(v)
                           for v in point)):
            raise UserError(f"{name}[{k}] = {point!r} is invalid: must be "
                            f"{size} finite numbers (m)")


@dataclass
class ChassisConfig:
    """The chassis the scissor stack stands on (illustrative defaults: a
    small slab scissor's, for the paper's 1 m wide, 1.35 m long
    platform)."""

    mass: float = 1200.0
    """kg."""
    center_of_mass: list[float] = field(
        default_factory=lambda: [0.6, 0.5, 0.35])
    """m, in the contact frame (the ground under O)."""
    deck_height: float = 0.5
    """m: the stack's base (O) above the ground."""
    wheels: list[list[float]] = field(default_factory=lambda: [
        [-0.2, -0.1], [1.4, -0.1], [1.4, 1.1], [-0.2, 1.1]])
    """[x, y] of each wheel's contact point (m, the contact frame); three
    or more (outriggers' pads are wheels too)."""
    tyre_stiffness: float = 5e5
    """N/m: each tyre's vertical stiffness."""
    moments_of_inertia: list[float] = field(
        default_factory=lambda: [169.0, 281.0, 400.0])
    """[I_xx, I_yy, I_zz] (kg m^2) about the centre of mass, axes of the
    contact frame: the default is a uniform 1.6 x 1.2 x 0.5 m box of the
    default mass. Used by the dynamic runs on wheels (``on_wheels``)."""
    wheel_radius: float = 0.15
    """m: each wheel is a braked sphere of this radius in the dynamic
    runs (its lowest point on the contact point)."""
    tyre_damping: float = 1e4
    """N s/m: each tyre's vertical damping in the dynamic runs (SAP's
    Kelvin-Voigt contact: its relaxation time is damping / stiffness;
    1e4 is a damping ratio of about 0.27 for a quarter of the default
    machine on 5e5 N/m)."""
    friction: float = 0.8
    """The tyres' Coulomb friction coefficient on the ground (dry concrete
    or asphalt: 0.8-0.9, Wong, Theory of Ground Vehicles, 4th ed. 2008,
    Table 1.3; illustrative)."""

    def validate(self, prefix: str = "stability.chassis") -> None:
        check_nonnegative(f"{prefix}.mass", self.mass)
        _check_points(f"{prefix}.center_of_mass", [self.center_of_mass], 3)
        check_nonnegative(f"{prefix}.deck_height", self.deck_height)
        _check_points(f"{prefix}.wheels", self.wheels, 2)
        check_positive(f"{prefix}.tyre_stiffness", self.tyre_stiffness)
        _check_points(f"{prefix}.moments_of_inertia",
                      [self.moments_of_inertia], 3)
        I = sorted(self.moments_of_inertia)
        if I[0] < 0 or I[0] + I[1] < I[2] * (1 - 1e-12):
            raise UserError(
                f"{prefix}.moments_of_inertia = {self.moments_of_inertia!r}"
                " is invalid: principal moments must be >= 0 and each at "
                "most the sum of the other two (kg m^2)")
        check_positive(f"{prefix}.wheel_radius", self.wheel_radius)
        check_nonnegative(f"{prefix}.tyre_damping", self.tyre_damping)
        check_positive(f"{prefix}.friction", self.friction)
        if self.wheel_radius > self.deck_height:
            raise UserError(
                f"{prefix}.wheel_radius = {self.wheel_radius!r} is invalid:"
                f" must be at most deck_height = {self.deck_height!r} m")
        hull = convex_hull(np.asarray(self.wheels, float))
        if len(hull) < 3:
            raise UserError(f"{prefix}.wheels = {self.wheels!r} is invalid:"
                            " the contact points must span an area (three "
                            "or more, not on one line)")


FEATURE_TYPES = ("curb", "pothole")


@dataclass
class GroundFeature:
    """What lies under one wheel in the dynamic runs on wheels
    (``on_wheels``; the static analysis takes level supports): a ``curb``,
    on which the wheel stands ``height`` higher from the start, or a
    ``pothole``: at ``time`` the ground under the wheel gives way and the
    wheel drops ``depth`` onto the hole's bottom (a drain cover or soft
    ground collapsing under a parked machine)."""

    wheel: int = 1
    """Which wheel (1 for the first of ``chassis.wheels``)."""
    type: str = "curb"
    """``curb`` or ``pothole``."""
    height: float = 0.1
    """m: a curb's height."""
    depth: float = 0.1
    """m: a pothole's depth."""
    time: float = 0.0
    """s: when a pothole's ground gives way."""

    def validate(self, prefix: str, wheels: int) -> None:
        if self.type not in FEATURE_TYPES:
            raise UserError(f"{prefix}.type = {self.type!r} is invalid: must "
                            f"be one of {', '.join(FEATURE_TYPES)}")
        if isinstance(self.wheel, bool) or not isinstance(self.wheel, int) \
                or not 1 <= self.wheel <= wheels:
            raise UserError(f"{prefix}.wheel = {self.wheel!r} is invalid: "
                            f"must be a wheel's number in [1, {wheels}]")
        size = self.height if self.type == "curb" else self.depth
        name = "height" if self.type == "curb" else "depth"
        check_positive(f"{prefix}.{name}", size)
        if size > 1.0:
            raise UserError(f"{prefix}.{name} = {size!r} is invalid: must "
                            "be at most 1 m")
        check_nonnegative(f"{prefix}.time", self.time)


@dataclass
class WindConfig:
    """Wind on the raised lift (``speed`` 0: none)."""

    speed: float = 12.5
    """m/s: the design wind (EN 280; ANSI/CSA: 0 indoors or 12.5)."""
    air_density: float = 1.25
    """kg/m^3."""
    force_coefficient: float = 1.0
    """The shape factor applied to every area (the standard's)."""
    platform_area: float = 1.0
    """m^2: the platform's, its rails' and its occupants' projected area,
    whatever the wind's direction (illustrative)."""
    stack_solidity: float = 0.3
    """The solid fraction of the scissor stack's envelope seen from the
    wind."""

    def validate(self, prefix: str = "stability.wind") -> None:
        for name in ("speed", "force_coefficient", "platform_area",
                     "stack_solidity"):
            check_nonnegative(f"{prefix}.{name}", getattr(self, name))
        check_positive(f"{prefix}.air_density", self.air_density)
        if self.stack_solidity > 1:
            raise UserError(f"{prefix}.stack_solidity = "
                            f"{self.stack_solidity!r} is invalid: must lie "
                            "in [0, 1]")

    @property
    def pressure(self) -> float:
        """q = rho v^2 / 2 (Pa)."""
        return 0.5 * self.air_density * self.speed**2


@dataclass
class StabilityConfig:
    """The static stability analysis of a scenario (its field
    ``stability``; the module docstring gives the method, the defaults
    are illustrative and the standard's values the user's)."""

    chassis: ChassisConfig = field(default_factory=ChassisConfig)
    wind: WindConfig = field(default_factory=WindConfig)
    slope_longitudinal: float = 0.0
    """deg: the ground rises toward +x by this angle."""
    slope_lateral: float = 0.0
    """deg: the ground rises toward +y by this angle."""
    manual_force: float = 400.0
    """N, horizontal, at rail height (the standard's per-person force
    times the persons)."""
    rail_height: float = 1.1
    """m above the platform."""
    overload_factor: float = 1.25
    """The rated load times this is what the analysis carries."""
    placements: list[list[float]] = field(default_factory=lambda: [
        [0.0, 0.0], [0.5, 0.4], [-0.5, 0.4], [-0.5, -0.4], [0.5, -0.4]])
    """[dx, dy] of the load from the platform's centre (m): the centre and
    the corners by default."""
    directions: int = 8
    """Horizontal directions of the wind and the manual force, evenly
    from +x."""
    heights: int = 11
    """Heights from h_0 to h_e, evenly."""
    required_margin: float = 1.0
    """The stabilizing over the overturning moment the allowed load keeps
    on every tipping line."""
    ground_features: list[GroundFeature] = field(default_factory=list)
    """Curbs and potholes under the wheels in the dynamic runs on wheels
    (``GroundFeature``; one per wheel at most)."""
    wind_direction: float = 0.0
    """deg from +x: the direction of the wind and the manual force in a
    dynamic run on wheels (``on_wheels``); the static analysis takes
    ``directions`` directions."""
    load_cutout: typing.Optional[float] = None
    """kg: the load-sensing system's threshold in runs: at rest at the
    start, an estimate above it blocks all motion (EN 280, A92.20;
    ``lift_drake.interlocks``). None: no load sensing in runs."""
    tilt_cutout: typing.Optional[float] = None
    """deg: the tilt sensor's limit in runs on wheels: above it raising
    is cut out and the platform held (A92.20; ``lift_drake.interlocks``).
    None: no tilt sensor."""
    sensing_trip_factor: float = 1.2
    """Overload sensing must trip after the rated load and before this
    times it (EN 280, ANSI A92.20: 120 %; ``lift_drake.load_sensing``)."""
    on_wheels: bool = False
    """The SAP plant's dynamic runs stand the lift on this chassis: a free
    body on its wheels' compliant contacts with the sloped ground, wind
    and the manual force applied (``lift_drake.chassis``). False: the
    base welded to the world, as in the paper."""

    def validate(self, prefix: str = "stability") -> "StabilityConfig":
        self.chassis.validate(f"{prefix}.chassis")
        self.wind.validate(f"{prefix}.wind")
        for name in ("slope_longitudinal", "slope_lateral"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and abs(value) < 45):
                raise UserError(f"{prefix}.{name} = {value!r} is invalid: "
                                "must be a number of degrees in (-45, 45)")
        if not isinstance(self.on_wheels, bool):
            raise UserError(f"{prefix}.on_wheels = {self.on_wheels!r} is "
                            "invalid: must be true or false")
        wheels = len(self.chassis.wheels)
        for k, feature in enumerate(self.ground_features):
            feature.validate(f"{prefix}.ground_features[{k}]", wheels)
        used = [f.wheel for f in self.ground_features]
        if len(set(used)) < len(used):
            raise UserError(f"{prefix}.ground_features = wheels {used} is "
                            "invalid: one feature per wheel at most")
        if isinstance(self.wind_direction, bool) or not isinstance(
                self.wind_direction, (int, float)) or not math.isfinite(
                self.wind_direction):
            raise UserError(f"{prefix}.wind_direction = "
                            f"{self.wind_direction!r} is invalid: must be a "
                            "finite number of degrees")
        check_nonnegative(f"{prefix}.manual_force", self.manual_force)
        check_nonnegative(f"{prefix}.rail_height", self.rail_height)
        check_positive(f"{prefix}.overload_factor", self.overload_factor)
        check_positive(f"{prefix}.required_margin", self.required_margin)
        if not (isinstance(self.sensing_trip_factor, (int, float))
                and 1 < self.sensing_trip_factor < 10):
            raise UserError(f"{prefix}.sensing_trip_factor = "
                            f"{self.sensing_trip_factor!r} is invalid: must "
                            "lie in (1, 10)")
        _check_points(f"{prefix}.placements", self.placements, 2)
        for name in ("directions", "heights"):
            value = getattr(self, name)
            if not (isinstance(value, int) and 1 <= value <= 1000):
                raise UserError(f"{prefix}.{name} = {value!r} is invalid: "
                                "must be a whole number in [1, 1000]")
        cases = self.heights * len(self.placements) * self.directions
        if cases > MAX_CASES:
            raise UserError(f"{prefix}: {cases:,} cases (heights x "
                            "placements x directions) is invalid: at most "
                            f"{MAX_CASES:,}")
        return self


def convex_hull(points: np.ndarray) -> np.ndarray:
    """The convex hull of 2D ``points``, counter-clockwise (Andrew's
    monotone chain); collinear points left out."""
    pts = sorted(map(tuple, np.asarray(points, float)))
    if len(pts) < 3:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-12:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-12:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def ground_rotation(config: StabilityConfig) -> np.ndarray:
    """R: the contact frame's axes in the world (the module docstring)."""
    a = math.radians(config.slope_longitudinal)
    b = math.radians(config.slope_lateral)
    rot_y = np.array([[math.cos(-a), 0, math.sin(-a)], [0, 1, 0],
                      [-math.sin(-a), 0, math.cos(-a)]])
    rot_x = np.array([[1, 0, 0], [0, math.cos(b), -math.sin(b)],
                      [0, math.sin(b), math.cos(b)]])
    return rot_y @ rot_x


@dataclass
class Loads:
    """The forces on the machine at one height, in the contact frame:
    each a (point, force) pair, grouped by what they come from."""

    dead: list
    """(point, force) of the weights of the stack and the chassis."""
    payload_point: np.ndarray
    """Where the load sits for each placement (n, 3)."""
    unit_weight: np.ndarray
    """The weight of 1 kg (N, the gravity vector)."""
    payload_mass: float
    """kg carried: the rated load times the overload factor."""
    wind: list
    """Per direction: (point, force) of the wind and the manual force."""


def machine_loads(scenario, height: float) -> Loads:
    """The loads of ``scenario.stability`` at ``height``."""
    from lift_drake.mechanism import lift_mechanism

    config = scenario.stability
    lift = scenario.lift
    R = ground_rotation(config)
    gravity = R.T @ np.array([0.0, 0.0, -lift.g])
    deck = np.array([0.0, 0.0, config.chassis.deck_height])
    mechanism = lift_mechanism(lift, height)
    dead = [(np.asarray(b.position, float) + deck, b.mass * gravity)
            for b in mechanism.bodies]
    dead.append((np.asarray(config.chassis.center_of_mass, float),
                 config.chassis.mass * gravity))
    platform = next(b for b in mechanism.bodies if b.name == "platform")
    centre = np.asarray(platform.position, float) + deck
    payload = np.array([centre + [dx, dy, 0.0]
                        for dx, dy in config.placements])
    wind = [[(point + deck, R.T @ force) for point, force in
             horizontal_loads(config, lift, height,
                              2 * math.pi * k / config.directions,
                              centre - deck)]
            for k in range(config.directions)]
    return Loads(dead=dead, payload_point=payload,
                 unit_weight=gravity,
                 payload_mass=config.overload_factor
                 * lift.inertia.load_mass, wind=wind)


def horizontal_loads(config: StabilityConfig, lift, height: float,
                     phi: float, platform_centre=None) -> list:
    """The wind and the manual force toward the world's horizontal
    direction ``phi`` (rad from +x) at ``height``: (point, force) of the
    wind on the platform (at half the rail height above its centre), on
    the stack (at its envelope's centre) and of the manual force (at rail
    height), points in the stack's base frame, forces in the world (the
    module docstring). ``platform_centre``: the platform's centroid at
    ``height`` (base frame), computed when not given."""
    from lift_drake.mechanism import lift_mechanism

    if platform_centre is None:
        platform_centre = next(
            b for b in lift_mechanism(lift, height).bodies
            if b.name == "platform").position
    centre = np.asarray(platform_centre, float)
    q = config.wind.pressure * config.wind.force_coefficient
    span = lift.L * math.cos(lift.theta_of_height(height))
    width = lift.geometry.platform_width
    along = np.array([math.cos(phi), math.sin(phi), 0.0])
    stack_area = config.wind.stack_solidity * height * (
        span * abs(math.sin(phi)) + width * abs(math.cos(phi)))
    return [(centre + [0, 0, config.rail_height / 2],
             q * config.wind.platform_area * along),
            (np.array([span / 2, width / 2, height / 2]), q * stack_area
             * along),
            (centre + [0, 0, config.rail_height],
             config.manual_force * along)]


def wheel_reactions(wheels: np.ndarray, stiffness: float, forces,
                    support=None) -> np.ndarray:
    """The normal reaction of each wheel (N, along the ground's normal)
    balancing ``forces`` [(point, force)] with a rigid chassis on tyres of
    equal ``stiffness`` (the module docstring); negative: a wheel that
    would have to pull. ``support``: each wheel's ground height (m, 0:
    the plane; a curb's height), which compresses its tyre that much
    more: N_i = k (w + a y_i + b x_i + s_i)."""
    x, y = wheels[:, 0], wheels[:, 1]
    s = np.zeros(len(x)) if support is None else np.asarray(support, float)
    force = sum(f for _, f in forces)
    moment = sum(np.cross(p, f) for p, f in forces)
    A = stiffness * np.array([
        [len(x), y.sum(), x.sum()],
        [y.sum(), (y * y).sum(), (x * y).sum()],
        [x.sum(), (x * y).sum(), (x * x).sum()]])
    # sum N + F_z = 0; sum y N + M_x = 0; sum -x N + M_y = 0.
    w, a, b = np.linalg.solve(A, np.array(
        [-force[2], -moment[0], moment[1]])
        - stiffness * np.array([s.sum(), (y * s).sum(), (x * s).sum()]))
    return stiffness * (w + a * y + b * x + s)


def tipping_moments(hull: np.ndarray, forces) -> tuple:
    """(overturning, stabilizing) moments (N m, >= 0) of ``forces`` about
    each edge of the counter-clockwise ``hull``: arrays over the edges."""
    overturning, stabilizing = [], []
    for k in range(len(hull)):
        a = np.append(hull[k], 0.0)
        b = np.append(hull[(k + 1) % len(hull)], 0.0)
        e = (b - a) / np.linalg.norm(b - a)
        moments = np.array([e @ np.cross(p - a, f) for p, f in forces])
        overturning.append(moments[moments > 0].sum())
        stabilizing.append(-moments[moments < 0].sum())
    return np.array(overturning), np.array(stabilizing)


@dataclass
class StabilityCase:
    """One height, placement and direction."""

    height: float
    placement: int
    direction: float
    """deg from +x (world, horizontal)."""
    reactions: np.ndarray
    """N per wheel."""
    margin: float
    """Smallest stabilizing / overturning moment over the tipping lines
    (inf: nothing overturns)."""
    tipping_line: int
    """The edge (of ``StabilityResult.hull``) of the smallest margin."""
    overturning: float
    stabilizing: float

    @property
    def smallest_reaction(self) -> float:
        return float(self.reactions.min())


@dataclass
class StabilityResult:
    """Every case, the allowed rated load per height, the support polygon
    and the centre of gravity's track."""

    scenario: object
    hull: np.ndarray
    cases: list
    allowed_load: dict
    """height -> the largest rated load (kg) with ``required_margin`` on
    every tipping line at every placement and direction (inf: any)."""
    gravity_track: dict
    """placement -> (heights, (n, 2) points): where the line of the
    resultant of the weights (no wind) meets the ground."""

    def worst(self) -> StabilityCase:
        return min(self.cases, key=lambda c: c.margin)

    def lowest_reaction(self) -> StabilityCase:
        return min(self.cases, key=lambda c: c.smallest_reaction)

    def stands(self) -> bool:
        """Every case keeps the required margin on every wheel."""
        return (self.worst().margin
                >= self.scenario.stability.required_margin
                and self.lowest_reaction().smallest_reaction >= 0)

    @functools.cached_property
    def sensing(self):
        """The overload sensing window for the scenario's rated load
        (``load_sensing.sensing_window``; None without a rated load)."""
        from lift_drake.load_sensing import sensing_window

        rated = self.scenario.lift.inertia.load_mass
        if rated <= 0:
            return None
        return sensing_window(self.scenario.lift, rated,
                              self.scenario.stability.sensing_trip_factor)

    @functools.cached_property
    def sensing_in_motion(self):
        """``load_sensing.motion_estimates`` along the scenario's plan
        (its controller's ``motion_plan``: the tracking controllers' plan,
        eq. 8's smoothstep over T_a for the paper's); None without a
        rated load."""
        from lift_drake.controllers import CONTROLLERS
        from lift_drake.load_sensing import motion_estimates

        scenario = self.scenario
        lift = scenario.lift
        if lift.inertia.load_mass <= 0:
            return None
        plan = CONTROLLERS.get(scenario.controller).motion_plan(scenario)
        return motion_estimates(lift, plan)


def analyze_stability(scenario) -> StabilityResult:
    """The static stability of ``scenario`` (its ``stability`` settings)
    over its heights x placements x directions."""
    config = scenario.stability.validate()
    lift = scenario.lift
    wheels = np.asarray(config.chassis.wheels, float)
    hull = convex_hull(wheels)
    k = config.chassis.tyre_stiffness
    heights = np.linspace(lift.physical.initial_height,
                          lift.physical.final_height, config.heights)
    cases, allowed, track = [], {}, {}
    for h in heights:
        loads = machine_loads(scenario, float(h))
        # The moments of everything but the load, per direction: the
        # allowed load's closed form needs them at every placement.
        fixed = [tipping_moments(hull, [*loads.dead, *extra])
                 for extra in loads.wind]
        load_limit = math.inf
        for j, point in enumerate(loads.payload_point):
            payload = (point, loads.payload_mass * loads.unit_weight)
            weights = [*loads.dead, payload]
            total = sum(f for _, f in weights)
            moment = sum(np.cross(p, f) for p, f in weights)
            # The resultant's line through the ground: r x F = M, r_z = 0.
            track.setdefault(j, ([], []))
            track[j][0].append(float(h))
            track[j][1].append([-moment[1] / total[2], moment[0] / total[2]])
            over, stab = tipping_moments(hull, [(point, loads.unit_weight)])
            unit = over - stab          # 1 kg there, > 0 overturning
            for d, extra in enumerate(loads.wind):
                forces = weights + extra
                over, stab = tipping_moments(hull, forces)
                with np.errstate(divide="ignore"):
                    margins = np.where(over > 0, stab / np.where(
                        over > 0, over, 1.0), math.inf)
                edge = int(np.argmin(margins))
                cases.append(StabilityCase(
                    height=float(h), placement=j,
                    direction=360.0 * d / config.directions,
                    reactions=wheel_reactions(wheels, k, forces),
                    margin=float(margins[edge]), tipping_line=edge,
                    overturning=float(over[edge]),
                    stabilizing=float(stab[edge])))
                load_limit = min(load_limit, _allowed(
                    *fixed[d], unit, config.required_margin))
        allowed[float(h)] = load_limit / config.overload_factor
    return StabilityResult(scenario=scenario, hull=hull, cases=cases,
                           allowed_load=allowed,
                           gravity_track={j: (hs, np.array(points))
                                          for j, (hs, points)
                                          in track.items()})


def _allowed(over, stab, unit, required: float) -> float:
    """The largest payload mass (kg) with ``required`` margin on every
    tipping line, the other loads overturning by ``over`` and stabilizing
    by ``stab`` about each; ``unit``: the signed moment of 1 kg at the
    placement about each line (> 0 overturning)."""
    limit = math.inf
    for o, s, c in zip(over, stab, unit):
        # About a line the load overturns (c > 0) its mass is bounded;
        # about the others it only stabilizes, and bounds nothing.
        if c > 0:
            limit = min(limit, max(0.0, (s - required * o) / (required * c)))
    return limit


def cases_csv(result: StabilityResult) -> str:
    """A row per case (SI units)."""
    n = len(result.scenario.stability.chassis.wheels)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["height", "placement_dx", "placement_dy", "direction",
                     *(f"reaction_{i + 1}" for i in range(n)),
                     "smallest_reaction", "tipping_line", "overturning",
                     "stabilizing", "margin"])
    placements = result.scenario.stability.placements
    for c in result.cases:
        writer.writerow([f"{c.height:.6g}", *placements[c.placement],
                         f"{c.direction:g}",
                         *(f"{r:.9g}" for r in c.reactions),
                         f"{c.smallest_reaction:.9g}", c.tipping_line,
                         f"{c.overturning:.9g}", f"{c.stabilizing:.9g}",
                         f"{c.margin:.9g}"])
    return buffer.getvalue()


def _case_dict(result, case: StabilityCase) -> dict:
    return {"height": case.height,
            "placement": result.scenario.stability.placements[case.placement],
            "direction_deg": case.direction, "margin": case.margin,
            "tipping_line": result.hull[[case.tipping_line, (
                case.tipping_line + 1) % len(result.hull)]].tolist(),
            "overturning": case.overturning,
            "stabilizing": case.stabilizing,
            "reactions": case.reactions.tolist()}


def summary(result: StabilityResult) -> dict:
    """The worst case, the lowest wheel reaction and the allowed load."""
    config = result.scenario.stability
    worst = result.worst()
    window = result.sensing
    return {"cases": len(result.cases),
            "stands": result.stands(),
            "required_margin": config.required_margin,
            "worst_case": _case_dict(result, worst),
            "lowest_reaction": _case_dict(result, result.lowest_reaction()),
            "rated_load": result.scenario.lift.inertia.load_mass,
            "allowed_rated_load": {f"{h:.6g}": v for h, v
                                   in result.allowed_load.items()},
            "load_sensing": None if window is None else {
                "estimate_band_max": float(window.band.max()),
                "threshold_above": window.lowest,
                "threshold_below": window.highest,
                "one_threshold": window.feasible,
                "motion_error_max": float(
                    result.sensing_in_motion.error[
                        result.sensing_in_motion.largest])}}


def summary_text(result: StabilityResult) -> str:
    """Per height: the smallest margin, where, the smallest reaction and
    the allowed rated load."""
    config = result.scenario.stability
    lines = [f"static stability of {result.scenario.name}: "
             f"{len(result.cases):,} cases ({config.heights} heights x "
             f"{len(config.placements)} placements x {config.directions} "
             f"directions), wind {config.wind.speed:g} m/s, manual force "
             f"{config.manual_force:g} N, load x {config.overload_factor:g},"
             f" slope {config.slope_longitudinal:g} deg long., "
             f"{config.slope_lateral:g} deg lat. (illustrative values unless"
             " the scenario sets the standard's)",
             f"{'h (m)':>7s}{'margin':>9s}{'dir (deg)':>11s}"
             f"{'placement':>14s}{'min wheel (N)':>15s}"
             f"{'allowed load (kg)':>19s}"]
    for h, allowed in result.allowed_load.items():
        here = [c for c in result.cases if c.height == h]
        worst = min(here, key=lambda c: c.margin)
        lowest = min(c.smallest_reaction for c in here)
        dx, dy = config.placements[worst.placement]
        lines.append(f"{h:7.3f}{worst.margin:9.3f}{worst.direction:11g}"
                     f"{f'({dx:g}, {dy:g})':>14s}{lowest:15.6g}"
                     f"{allowed:19.6g}")
    worst = result.worst()
    verdict = "stands" if result.stands() else "DOES NOT STAND"
    lines.append(f"worst margin {worst.margin:.4g} at h = {worst.height:.3f}"
                 f" m, direction {worst.direction:g} deg (required "
                 f"{config.required_margin:g}): it {verdict}")
    window = result.sensing
    if window is not None:
        lines.append(window.text(result.scenario.lift.inertia.load_mass,
                                 config.sensing_trip_factor))
        lines.append(result.sensing_in_motion.text())
    return "\n".join(lines)


def stability_figure(result: StabilityResult):
    """The support polygon with the centre of gravity's track (a) and the
    allowed rated load against the height (b)."""
    import matplotlib.pyplot as plt

    figure, (plan, chart) = plt.subplots(1, 2, figsize=(11, 4.5))
    hull = np.vstack([result.hull, result.hull[:1]])
    plan.plot(hull[:, 0], hull[:, 1], "k-", label="tipping lines")
    wheels = np.asarray(result.scenario.stability.chassis.wheels, float)
    plan.plot(wheels[:, 0], wheels[:, 1], "ks", label="wheels")
    for j, (heights, points) in result.gravity_track.items():
        dx, dy = result.scenario.stability.placements[j]
        plan.plot(points[:, 0], points[:, 1], "o-", ms=3,
                  label=f"load at ({dx:g}, {dy:g})")
    plan.set_aspect("equal")
    plan.set_xlabel("x (m)")
    plan.set_ylabel("y (m)")
    plan.set_title("(a) support polygon and the weights' resultant, h_0 to "
                   "h_e (no wind)", fontsize=9)
    plan.legend(fontsize=7)
    plan.grid(True, alpha=0.3)
    heights = list(result.allowed_load)
    allowed = [result.allowed_load[h] for h in heights]
    finite = [a for a in allowed if math.isfinite(a)]
    top = max(finite + [result.scenario.lift.inertia.load_mass]) * 1.2
    chart.plot(heights, [a if math.isfinite(a) else np.nan
                         for a in allowed], "o-", label="allowed rated load")
    unlimited = [h for h, a in zip(heights, allowed) if not math.isfinite(a)]
    if unlimited:
        chart.plot(unlimited, [0.97 * top] * len(unlimited), "^", color="C0",
                   label="any load (inside every tipping line, it only "
                   "stabilizes)")
    chart.axhline(result.scenario.lift.inertia.load_mass, color="C3",
                  ls="--", label="rated load")
    chart.set_xlabel("platform height h (m)")
    chart.set_ylabel("rated load (kg)")
    chart.set_ylim(0, top)
    config = result.scenario.stability
    chart.set_title(f"(b) allowed load: margin {config.required_margin:g}, "
                    f"wind {config.wind.speed:g} m/s, slope "
                    f"{config.slope_longitudinal:g}/{config.slope_lateral:g}"
                    " deg", fontsize=9)
    chart.legend(fontsize=8)
    chart.grid(True, alpha=0.3)
    figure.suptitle(f"Static stability of {result.scenario.name}",
                    fontsize=10)
    figure.tight_layout()
    return figure


def write_stability(folder, result: StabilityResult) -> list:
    """stability_cases.csv, stability_summary.json and stability.png,
    published together into the output folder ``folder``."""
    from lift_drake.figures import save_figure
    from lift_drake.outputs import publish

    with publish(folder, "stability") as staging:
        staging.write_text("stability_cases.csv", cases_csv(result))
        staging.write_text("stability_summary.json", json.dumps(
            summary(result), indent=2, allow_nan=True) + "\n")
        save_figure(stability_figure(result), staging.file("stability.png"))
    return staging.published()
