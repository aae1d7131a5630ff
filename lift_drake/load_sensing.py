"""Overload sensing from the actuator's force (issue 24, section 5):
what a load-sensing system that weighs the platform by the force holding
it at rest can tell, and whether one threshold meets the standards'
window.

At rest the actuator's force is eq. (39) generalized, affine in the
payload m: F(h, m) = F_0(h) + m f_1(h) (``design.equilibrium_force``);
the estimate inverts it, m_hat = (F - F_0(h)) / f_1(h). With Coulomb
friction on the four roller guides (``lift.friction.coulomb`` F_C, each
roller sliding at |ds/dtheta| theta') the lift holds at rest for any
force within the dead band F(h, m) +- 4 F_C |ds/dtheta| / |dq/dtheta|
(q the actuated coordinate; 4 F_C for the paper's roller), so the
estimate of a payload m lies anywhere in m +- 4 F_C |ds/dtheta| /
(|dq/dtheta| |f_1(h)|): its error band, the same for every payload.

The window (EN 280, ANSI A92.20: the sensing triggers after the rated
load is reached and before 120 % of it is exceeded; the factor is the
user's, ``trip_factor``): a threshold T on m_hat works at every height
when no estimate of the rated load reaches it and every estimate of
trip_factor x the rated load does, i.e. max_h (rated + band) < T <
min_h (trip_factor rated - band). Inertia during motion adds to the
force and is not covered here (the sensing acts at rest).
"""

import math
from dataclasses import dataclass

import numpy as np

from lift_drake.design import equilibrium_force_at_height
from lift_drake.errors import UserError


def _with_load(lift, mass: float):
    import copy

    other = copy.deepcopy(lift)
    other.inertia.load_mass = mass
    return other


def force_per_kilogram(lift, height: float) -> tuple[float, float]:
    """(F_0(h), f_1(h)): eq. (39) at ``height`` with no payload (N) and
    its growth per kilogram of payload (N/kg)."""
    empty = equilibrium_force_at_height(_with_load(lift, 0.0), height)
    one = equilibrium_force_at_height(_with_load(lift, 1.0), height)
    return empty, one - empty


def load_estimate(lift, height: float, force: float) -> float:
    """m_hat (kg): the payload whose force at rest at ``height`` is
    ``force`` (N, the actuator's, as eq. 39 signs it)."""
    empty, per_kg = force_per_kilogram(lift, height)
    return (force - empty) / per_kg


def dead_band(lift, height: float) -> float:
    """N: the half-width of the forces at which the lift holds at rest at
    ``height`` (the guides' Coulomb friction through the kinematics)."""
    theta = lift.theta_of_height(height)
    ds = lift.L * math.sin(theta)              # |ds/dtheta|
    dq = abs(lift.actuator.kinematics(lift, theta)[1])
    return 4 * lift.friction.coulomb * ds / dq


def estimate_band(lift, height: float) -> float:
    """kg: the half-width of the estimates of any payload at ``height``."""
    return dead_band(lift, height) / abs(force_per_kilogram(lift,
                                                            height)[1])


@dataclass
class SensingWindow:
    """Whether one threshold on m_hat meets the window over the heights."""

    heights: np.ndarray
    band: np.ndarray
    """kg: the estimate's half-width at each height."""
    lowest: float
    """kg: the threshold must exceed this (the rated load's highest
    estimate)."""
    highest: float
    """kg: and stay below this (trip_factor x rated's lowest estimate)."""

    @property
    def feasible(self) -> bool:
        return self.lowest < self.highest

    def text(self, rated: float, trip_factor: float) -> str:
        worst = int(np.argmax(self.band))
        line = (f"load sensing by the actuator's force at rest: estimate "
                f"+- {self.band[worst]:.4g} kg at h = "
                f"{self.heights[worst]:.3g} m at worst (the guides' "
                f"friction); ")
        if self.feasible:
            return line + (f"one threshold in ({self.lowest:.6g}, "
                           f"{self.highest:.6g}) kg trips between {rated:g} "
                           f"kg and {trip_factor:g} x at every height")
        return line + (f"no single threshold trips between {rated:g} kg "
                       f"and {trip_factor:g} x at every height (it needs "
                       f"one above {self.lowest:.6g} and below "
                       f"{self.highest:.6g} kg): sense by height, or "
                       "reduce the friction")


@dataclass
class MotionEstimates:
    """What the estimate reads while the platform follows a plan
    (``motion_estimates``)."""

    time: np.ndarray
    height: np.ndarray
    error: np.ndarray
    """kg: m_hat - m along the plan (0 at rest)."""

    @property
    def largest(self) -> int:
        """The index of the largest |error|."""
        return int(np.argmax(np.abs(self.error)))

    def text(self) -> str:
        k = self.largest
        return (f"while the plan moves it (the inertia): the estimate is off "
                f"by up to {self.error[k]:+.4g} kg (t = {self.time[k]:.3g} "
                f"s, h = {self.height[k]:.3g} m); the standards let a "
                "movement finish, so the cutout weighs at rest")


def motion_estimates(lift, plan, points: int = 201) -> MotionEstimates:
    """The load estimate from the actuator's force while the platform
    follows ``plan`` (a PiecewisePolynomial h(t)), without friction: the
    force the minimal model needs along it (eqs. 47-59,
    ``plans.plan_reference``) in ``load_estimate``, at ``points`` times
    from the plan's start to its end. Its error is the inertia's and the
    viscous friction's share of the force, read as payload."""
    from lift_drake.controllers.plans import plan_reference

    times = np.linspace(plan.start_time(), plan.end_time(), points)
    mass = lift.inertia.load_mass
    heights, errors = [], []
    for t in times:
        height = float(plan.value(t)[0, 0])
        force = plan_reference(lift, plan, float(t))[2]
        heights.append(height)
        errors.append(load_estimate(lift, height, force) - mass)
    return MotionEstimates(time=times, height=np.array(heights),
                           error=np.array(errors))


def sensing_window(lift, rated: float, trip_factor: float = 1.2,
                   points: int = 41) -> SensingWindow:
    """The window of a threshold on m_hat over the heights from h_0 to
    h_e (the module docstring)."""
    if not (isinstance(rated, (int, float)) and rated > 0
            and math.isfinite(rated)):
        raise UserError(f"rated load = {rated!r} is invalid: must be a "
                        "finite number > 0 (kg)")
    if not (isinstance(trip_factor, (int, float)) and trip_factor > 1):
        raise UserError(f"trip_factor = {trip_factor!r} is invalid: must be "
                        "a number > 1")
    heights = np.linspace(lift.physical.initial_height,
                          lift.physical.final_height, points)
    band = np.array([estimate_band(lift, h) for h in heights])
    return SensingWindow(heights=heights, band=band,
                         lowest=float(rated + band.max()),
                         highest=float(trip_factor * rated - band.max()))
