"""Motion plans of the platform and what they ask of the actuator.

A plan is the platform height h(t) from h_0 to h_e as a Drake
``PiecewisePolynomial`` (``platform``), exact for both kinds:

* ``smoothstep_plan``: h_0 + (h_e - h_0) f_u(t / T_a), the paper's eq. (8)
  shape (a cubic Hermite segment, zero end speeds);
* ``s_curve_plan``: the jerk-limited (seven-segment) profile from the
  platform's maximum speed, acceleration and jerk: piecewise-constant jerk,
  so piecewise-cubic h, exactly cubic Hermite segments between its breaks.

``plan_reference`` maps a plan through the lift's kinematics (Section 4.1:
theta = asin(h / L), s = L cos(theta)) to the actuator coordinate and
speed [s, s'] and to the minimal model's inverse dynamics along it (the
force eqs. 47-59 need to follow it), exactly, at any time;
``PlanReference_`` is it as a Drake System.
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.trajectories import PiecewisePolynomial

from lift_drake.errors import UserError
from lift_drake.parameters import LiftParameters, check_positive
from lift_drake.scalars import template_system


def smoothstep_plan(h_0: float, h_e: float,
                    actuation_time: float) -> PiecewisePolynomial:
    """h(t) = h_0 + (h_e - h_0)(3 tau^2 - 2 tau^3), tau = t / T_a (eq. 8's
    smoothstep), h_e after T_a."""
    check_positive("actuation_time", actuation_time)
    return PiecewisePolynomial.CubicHermite(
        [0.0, actuation_time], [[h_0, h_e]], [[0.0, 0.0]])


@dataclass
class SCurveLimits:
    """Limits of the platform's motion for ``s_curve_plan``."""

    max_speed: float = 0.5
    """|h'| (m/s)."""
    max_acceleration: float = 1.0
    """|h''| (m/s^2)."""
    max_jerk: float = 5.0
    """|h'''| (m/s^3)."""

    def validate(self, prefix: str = "plan") -> "SCurveLimits":
        for name in ("max_speed", "max_acceleration", "max_jerk"):
            check_positive(f"{prefix}.{name}", getattr(self, name))
        return self


def _ramp_time(speed: float, a_max: float, j_max: float) -> float:
    """Duration of a jerk-limited ramp from rest to ``speed``."""
    if speed * j_max <= a_max**2:                  # a_max is not reached
        return 2.0 * math.sqrt(speed / j_max)
    return speed / a_max + a_max / j_max


def s_curve_plan(h_0: float, h_e: float,
                 limits: SCurveLimits) -> PiecewisePolynomial:
    """The time-optimal jerk-limited profile from h_0 to h_e at rest: jerk
    +-j_max, acceleration within a_max, speed within v_max, symmetric.
    The cruise speed is v_max when the distance allows it, else the speed
    whose two ramps cover the distance exactly (found by bisection: the
    ramps' distance v T_ramp(v) grows with v)."""
    limits.validate()
    distance = abs(h_e - h_0)
    if distance == 0:
        raise UserError("the plan's start and target heights are equal: "
                        "there is no motion to plan")
    v_max, a_max, j_max = (limits.max_speed, limits.max_acceleration,
                           limits.max_jerk)
    speed = v_max
    if v_max * _ramp_time(v_max, a_max, j_max) > distance:
        low, high = 0.0, v_max
        for _ in range(200):
            speed = 0.5 * (low + high)
            if speed * _ramp_time(speed, a_max, j_max) > distance:
                high = speed
            else:
                low = speed
        speed = low
    ramp = _ramp_time(speed, a_max, j_max)
    a_peak = min(a_max, math.sqrt(speed * j_max))
    t_jerk = a_peak / j_max
    cruise = (distance - speed * ramp) / speed
    # Jerk per segment: +j, 0, -j (accelerate), 0 (cruise), -j, 0, +j.
    durations = [t_jerk, ramp - 2 * t_jerk, t_jerk, cruise, t_jerk,
                 ramp - 2 * t_jerk, t_jerk]
    jerks = [j_max, 0.0, -j_max, 0.0, -j_max, 0.0, j_max]
    sign = 1.0 if h_e > h_0 else -1.0
    times, h, v, a = [0.0], [0.0], [0.0], [0.0]
    for duration, jerk in zip(durations, jerks):
        if duration < 1e-12:          # a phase the limits leave out
            continue
        dt = duration
        h.append(h[-1] + v[-1] * dt + a[-1] * dt**2 / 2 + jerk * dt**3 / 6)
        v.append(v[-1] + a[-1] * dt + jerk * dt**2 / 2)
        a.append(a[-1] + jerk * dt)
        times.append(times[-1] + dt)
    h = np.array(h) * distance / h[-1]           # remove round-off drift
    v = np.clip(np.array(v), 0.0, None)
    v[-1] = 0.0
    return PiecewisePolynomial.CubicHermite(
        times, [h_0 + sign * h], [sign * v])


def plan_reference(params: LiftParameters, platform: PiecewisePolynomial,
                   t: float, load_mass=None, hold: float = math.inf
                   ) -> tuple:
    """(s_ref, s_ref', F_ff) at time ``t`` (clamped to the plan): the
    plan through the kinematics and the minimal model's inverse dynamics,
    exactly (no sampling): what ``PlanReference_`` outputs. From ``hold``
    on the platform is held at rest where the plan had it then (a safety
    cutout: ``lift_drake.interlocks``).

    With theta = asin(h / (N L)): theta' = h' / (N L cos theta) and
    theta'' = (h'' + N L sin(theta) theta'^2) / (N L cos theta); then
    F_c = (f_b(theta, theta') - I_e(theta) theta'') / (L sin theta)."""
    held = not platform.start_time() <= t < min(platform.end_time(), hold)
    t = min(max(t, platform.start_time()), platform.end_time(), hold)
    h = platform.value(t)[0, 0]
    # Before and after the plan the platform is held at rest: the end
    # values of h' and h'' (the smoothstep's h'' is not 0 there) do not
    # carry on.
    h_dot = 0.0 if held else platform.EvalDerivative(t, 1)[0, 0]
    h_ddot = 0.0 if held else platform.EvalDerivative(t, 2)[0, 0]
    H = params.top_height                          # N L, N stages
    theta = math.asin(h / H)
    theta_dot = h_dot / (H * math.cos(theta))
    theta_ddot = (h_ddot + H * math.sin(theta) * theta_dot**2) / (
        H * math.cos(theta))
    force = _inverse_dynamics(params, theta, theta_dot, theta_ddot,
                              load_mass)
    q, dq = params.actuator.kinematics(params, theta)    # s, -L sin
    return (float(q), float(dq * theta_dot), float(force))


def _inverse_dynamics(p: LiftParameters, theta, theta_dot, theta_ddot,
                      load_mass=None):
    """F_c that gives the minimal model the motion (eqs. 48, 58-59)."""
    from lift_drake.models.minimal import equivalent_inertia

    L, g = p.L, p.g
    _, m_e, m_v = p.lumped_masses(load_mass)
    inertia = equivalent_inertia(p, np.cos(theta), np.sin(theta), load_mass)
    f_b = (-m_v * L**2 * np.sin(2 * theta) * theta_dot**2
           - m_e * g * L * np.cos(theta)
           - p.sigma_e * L**2 * np.sin(theta)**2 * theta_dot)
    # I_e theta'' = f_b + F dq/dtheta (eq. 58 with any actuator).
    return (inertia * theta_ddot - f_b) / p.actuator.kinematics(
        p, theta)[1]


@template_system("PlanReference_")
def PlanReference_(T):

    class Impl(LeafSystem_[T]):
        """Outputs ``reference_state`` [s_ref, s_ref'] and
        ``feedforward_force`` F_ff of a platform plan, computed at each
        evaluation from the plan's h, h', h'' (``plan_reference``); the
        load mass the feedforward assumes and the time from which the plan
        is held (``HOLD``, infinite unless a cutout acts) are numeric
        parameters. The plan
        depends on time only: under AutoDiffXd or Expression its outputs
        are constants (no derivative with respect to state or inputs)."""

        def _construct(self, params: LiftParameters,
                       platform: PiecewisePolynomial, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.params, self.platform = params, platform
            self.DeclareNumericParameter(BasicVector_[T](
                [params.inertia.load_mass]))
            self.DeclareNumericParameter(BasicVector_[T]([math.inf]))
            # One evaluation of the plan serves both outputs: they read
            # the cached ``plan`` port [s_ref, s_ref', F_ff].
            self._plan = self.DeclareVectorOutputPort(
                "plan", 3, self._values,
                {self.time_ticket(), self.all_parameters_ticket()})
            self.DeclareVectorOutputPort("reference_state", 2,
                                         self._reference)
            self.DeclareVectorOutputPort("feedforward_force", 1,
                                         self._feedforward)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.platform,
                            converter=converter)

        def _values(self, context, output):
            t = context.get_time()
            load = context.get_numeric_parameter(0).GetAtIndex(0)
            hold = context.get_numeric_parameter(HOLD).GetAtIndex(0)
            value = (lambda x: x) if T is float else (
                lambda x: x.value() if hasattr(x, "value") else
                x.Evaluate())
            output.SetFromVector(plan_reference(
                self.params, self.platform, value(t), value(load),
                value(hold)))

        def _reference(self, context, output):
            output.SetFromVector(self._plan.Eval(context)[:2])

        def _feedforward(self, context, output):
            output.SetAtIndex(0, self._plan.Eval(context)[2])

    return Impl


PlanReference = PlanReference_[None]

HOLD = 1
"""The index of ``PlanReference_``'s numeric parameter holding the time
from which the plan holds still."""


def hold_plan(plan, context, time: float) -> None:
    """Holds ``plan`` (a ``PlanReference``) still from ``time`` on in
    ``context`` (a root context), where it had the platform then; an
    earlier hold stays."""
    own = plan.GetMyMutableContextFromRoot(context)
    parameter = own.get_mutable_numeric_parameter(HOLD)
    parameter.SetAtIndex(0, min(parameter.GetAtIndex(0), time))
