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
``PlanReference`` is it as a Drake System evaluated in C++.
"""

import copy
import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram
from pydrake.trajectories import PiecewisePolynomial

from lift_drake.errors import UserError
from lift_drake.parameters import LiftParameters, check_positive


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
    exactly (no sampling): what ``PlanReference`` outputs (there in
    Drake's C++). From ``hold`` on the platform is held at rest where the
    plan had it then (a safety cutout: ``lift_drake.interlocks``)."""
    held = not platform.start_time() <= t < min(platform.end_time(), hold)
    t = min(max(t, platform.start_time()), platform.end_time(), hold)
    h = platform.value(t)[0, 0]
    # Before and after the plan the platform is held at rest: the end
    # values of h' and h'' (the smoothstep's h'' is not 0 there) do not
    # carry on.
    h_dot = 0.0 if held else platform.EvalDerivative(t, 1)[0, 0]
    h_ddot = 0.0 if held else platform.EvalDerivative(t, 2)[0, 0]
    return tuple(float(x) for x in actuator_reference(
        params, h, h_dot, h_ddot, load_mass, math.asin, math.cos))


def actuator_reference(params: LiftParameters, h, h_dot, h_ddot,
                       load_mass, asin, cos) -> tuple:
    """(s, s', F) for the platform's h, h', h'' (any scalar type; ``asin``
    and ``cos`` for it): with theta = asin(h / (N L)), theta' = h' / (N L
    cos theta) and theta'' = (h'' + N L sin(theta) theta'^2) / (N L cos
    theta); then F_c = (f_b(theta, theta') - I_e(theta) theta'') / (L sin
    theta) (eqs. 48, 58-59)."""
    H = params.top_height                          # N L, N stages
    theta = asin(h / H)
    theta_dot = h_dot / (H * cos(theta))
    theta_ddot = (h_ddot + h * theta_dot**2) / (H * cos(theta))
    force = _inverse_dynamics(params, theta, theta_dot, theta_ddot,
                              load_mass)
    q, dq = params.actuator.kinematics(params, theta)    # s, -L sin
    return q, dq * theta_dot, force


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


HELD_FOR = 1e9
"""s: how long ``held_at_the_end`` holds a plan's end (beyond it the
trajectory's height stays and its rates are zero all the same)."""


def held_at_the_end(platform: PiecewisePolynomial) -> PiecewisePolynomial:
    """``platform`` and a constant segment at its final height after it:
    at its end exactly (a break, where Drake evaluates the next segment)
    the rates are already zero, as ``plan_reference`` has them (the
    smoothstep's h'' is not zero there)."""
    end = platform.end_time()
    padded = copy.copy(platform)
    padded.ConcatenateInTime(PiecewisePolynomial.ZeroOrderHold(
        [end, end + HELD_FOR], np.full((1, 2), platform.value(end)[0, 0])))
    return padded


class PlanReference(Diagram):
    """The plan's reference for the actuator, in Drake's C++ (no Python
    per evaluation; float, AutoDiffXd, Expression): ``plan_reference``'s
    (s_ref, s_ref', F_ff). A ``TrajectorySource`` gives the plan's h, h',
    h'' at the time (``held_at_the_end``: at rest from the plan's end on),
    and a ``SymbolicVectorSystem`` maps them through the kinematics and
    the inverse dynamics (``actuator_reference``) and holds the platform
    still from the time a cutout holds it (``hold``).
    The trajectory lives in the system (``set_plan`` replaces it); the
    load mass the feedforward assumes and the time and height of the hold
    are numeric parameters of the context, which the controller's
    ``SetParameters`` sets (``set_plan``). The plan depends on time only:
    under AutoDiffXd or Expression its outputs are constants (no
    derivative with respect to state or inputs). Outputs ``plan`` [s_ref,
    s_ref', F_ff], ``reference_state`` [s_ref, s_ref'],
    ``feedforward_force`` F_ff."""

    def __init__(self, params: LiftParameters,
                 platform: PiecewisePolynomial):
        from pydrake.symbolic import Variable, asin, cos, if_then_else
        from pydrake.systems.framework import DiagramBuilder
        from pydrake.systems.primitives import MatrixGain, TrajectorySource

        from lift_drake.scalars import symbolic_function

        Diagram.__init__(self)
        self.platform = platform
        self._params = params
        builder = DiagramBuilder()
        self._heights = builder.AddNamedSystem("height", TrajectorySource(
            held_at_the_end(platform), output_derivative_order=2,
            zero_derivatives_beyond_limits=True))
        t = Variable("t")
        h, h_dot, h_ddot = (Variable(n) for n in ("h", "h_dot", "h_ddot"))
        load, stop, h_stop = (Variable(n) for n in ("load_mass", "stop",
                                                    "h_stop"))
        # Still from a hold on (infinite unless a cutout acts; at t =
        # stop exactly, Drake's derivative of the condition is NaN, and
        # the end of the plan is the trajectory's: Linearize runs there).
        moving = if_then_else(t < stop, 1.0, 0.0)
        # numpy's sin and cos of an Expression (an object) raise its
        # invalid-value flag, though no number is computed here.
        with np.errstate(invalid="ignore"):
            law = list(actuator_reference(
                params, if_then_else(t < stop, h, h_stop), moving * h_dot,
                moving * h_ddot, load, asin, cos))
        self._reference = builder.AddNamedSystem(
            "reference", symbolic_function([h, h_dot, h_ddot], law,
                                           [load, stop, h_stop], time=t))
        builder.Connect(self._heights.get_output_port(),
                        self._reference.get_input_port())
        builder.ExportOutput(self._reference.get_output_port(), "plan")
        for name, rows in (("reference_state", [0, 1]),
                           ("feedforward_force", [2])):
            select = builder.AddNamedSystem(name, MatrixGain(
                np.eye(3)[rows]))
            builder.Connect(self._reference.get_output_port(),
                            select.get_input_port())
            builder.ExportOutput(select.get_output_port(), name)
        builder.BuildInto(self)
        self.set_name("plan")

    def set_plan(self, context, platform: PiecewisePolynomial,
                 load_mass: float) -> None:
        """Sets ``platform`` (not held) and the load mass the feedforward
        assumes (into ``context``, a root context)."""
        self.platform = platform
        self._heights.UpdateTrajectory(held_at_the_end(platform))
        self._reference.GetMyMutableContextFromRoot(context) \
            .get_mutable_numeric_parameter(0).SetFromVector(
                [load_mass, math.inf, 0.0])

    def batch(self, context, times) -> np.ndarray:
        """The ``plan`` output [s_ref, s_ref', F_ff] at ``times`` (N,)
        all at once, (N, 3), from the plan and the parameters in
        ``context`` (a root context): the trajectory's values and its
        derivatives' (as the ``TrajectorySource`` takes them) through
        ``actuator_reference`` on numpy, held from a hold's time on as
        the C++ law holds them (``tests/controllers/test_plans.py``
        compares the two)."""
        load, stop, h_stop = self._reference.GetMyContextFromRoot(
            context).get_numeric_parameter(0).CopyToVector()
        times = np.asarray(times, float)
        padded = held_at_the_end(self.platform)
        rate = padded.MakeDerivative()
        h, h_dot, h_ddot = (trajectory.vector_values(times)[0] for
                            trajectory in (padded, rate,
                                           rate.MakeDerivative()))
        moving = np.where(times < stop, 1.0, 0.0)
        with np.errstate(invalid="ignore"):
            return np.column_stack(np.broadcast_arrays(*actuator_reference(
                self._params, np.where(times < stop, h, h_stop),
                moving * h_dot, moving * h_ddot, load, np.arcsin,
                np.cos)))

    def hold(self, context, time: float) -> None:
        """Holds the plan still from ``time`` on in ``context`` (a root
        context), where it had the platform then (a cutout: ``LiftController
        .hold_motion``); an earlier hold stays."""
        parameter = self._reference.GetMyMutableContextFromRoot(context) \
            .get_mutable_numeric_parameter(0)
        if time < parameter.GetAtIndex(1):
            parameter.SetAtIndex(1, time)
            parameter.SetAtIndex(2, self.platform.value(min(max(
                time, self.platform.start_time()),
                self.platform.end_time()))[0, 0])
