"""Automatic tuning of the tracking controller and its plan to a
specification (``lift-drake tune SPEC.yaml``).

A ``TuningSpec`` states what the lift must do (from h_0 to h_e within a
motion time) and within which limits (actuator force, overshoot, settling
after the motion, platform acceleration), over a payload range. The
design variables are four:

* f_n and xi, the natural frequency and damping ratio of the loop
  linearized at theta_e, which the pole placement of eqs. (72)-(75) turns
  into k_c and sigma_c (``design.design_gains``); they start at the base
  scenario's (the paper's 5 Hz and 2);
* omega_i (rad/s), the integral action k_i = k_c omega_i, which removes
  what the feedforward's model misses (the payload, when the feedforward
  assumes a fixed nominal one, ``TuningSpec.nominal_payload``; by default
  it uses the payload the lift senses at rest, as a lift's overload
  sensing does);
* alpha, the plan's acceleration as a fraction of the acceleration
  limit. The S-curve (``plans.s_curve_plan``) takes a_max = alpha A_max,
  a jerk phase of a tenth of the motion time, and the lowest top speed
  that ends the motion within the motion time (the motion time is met by
  construction, or the plan cannot meet it at that acceleration).

Each variable is kept in a range where the minimal model's runs stay
cheap and meaningful (``Design.BOUNDS``).

A candidate is run on the minimal model at both ends of the payload range,
through a servo drive (saturation at the force limit, the spec's lag)
with the back-calculation anti-windup. Each limit gives a normalized
margin (limit - value) / limit; the tuner maximizes the smallest margin
over limits and payloads (the motion time's, 0 for a plan that fits, only
when negative) with scipy.optimize's Nelder-Mead, a
derivative-free local method (the metrics, a sampled peak, a settling
time, are not smooth in the design variables), started at the paper's pole
placement. A smallest margin >= 0 meets the specification; below 0 the
result is the best compromise and the limit with the smallest margin is the
one that binds. The winner is then checked again on the minimal model at the
scenario's own accuracy (Table 7) and on the SAP plant; when a check misses
a limit its own runs met, the next best candidates that met the
specification are checked in turn (``CHECK_FALLBACKS``) and the first that
passes is the result.

A base on a **hydraulic drive** keeps its drive and is tuned with its valve
controller (``controllers.valve``, ``ValveDesign``): three variables, the
damping ratio the pressure feedback gives the hydraulic resonance, the
position gain as a fraction of that resonance, and the plan's
acceleration fraction as above. The force limit becomes the drive's
limits: the chamber's peak pressure within ``max_pressure`` (default: the
relief's cracking pressure) and the flow the controller commands within
``max_flow`` (default: the pump's flow, beyond which the valve cannot
follow). The candidates run on the minimal model as above, at the base's
own integration (the implicit Radau 3 of the hydraulic scenarios), the
checks as above.

A base on an **electric drive** with a speed command keeps its drive and
is tuned with its speed controller (``controllers.speed``,
``SpeedDesign``): two variables, the position gain as a fraction of the
speed loop's bandwidth at h_e and the plan's acceleration fraction. The
force limit becomes the motor's: its current within ``max_current``
(default: the drive's I_max, where the inverter clamps it, so a margin
of 0 says the current saturated) and the speed the controller commands
within ``max_motor_speed`` (default: the no-load speed V_max / K_t,
beyond which the motor cannot follow). The candidates run on the minimal
model at the base's own integration, the checks as above.
"""

import json
import math
import time
import typing
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from lift_drake.errors import OutOfTime, RunError, UserError
from lift_drake.parameters import check_nonnegative, check_positive

MAX_EVALUATIONS = 10_000
"""The most candidates a specification may allow the optimizer."""
TUNING_PERIOD = 2e-3
"""s: the output period of the candidates' runs (``_quick``)."""
CANDIDATE_STEP_RATE = 1000.0
"""The integrator steps a simulated second a candidate's run may take
(``simulate``'s ``max_step_rate``): beyond it the run is cut and the
candidate fails. The force tuner's candidates take 70-450 (the last at
the corner of ``Design.BOUNDS``: 20 Hz, xi = 5), the hydraulic
scenarios' about 90; a valve loop that rings against the spool takes
1,200-6,000 and would cost up to two minutes a run (B1_hydraulic at 2000
kg with zeta_h = 0.05: 56 s to its end; cut at 0.85 s, after 6 s)."""
CHECK_FALLBACKS = 3
"""When the best candidate fails a check (the SAP plant's run beyond a
limit the minimal model's met), the next best candidates that met the
specification in their runs are checked, this many at most; the first
that passes is the result. raise_hydraulic's best of one run peaked at
0.6245 m/s^2 on the SAP plant at 0 kg against its 0.6 (0.3945 on the
minimal model; docs/drives.md: the SAP plant is the less damped at 0
kg)."""
MAX_RUN_SAMPLES = 1_000_000
"""The samples of a candidate's run at most (``scenario.MAX_SAMPLES``)."""
LIMITS = ("max_force", "max_overshoot", "max_settling_time",
          "max_acceleration", "motion_time")
"""The specification's limits on a force drive, in the order margins are
reported."""
VALVE_LIMITS = ("max_pressure", "max_flow") + LIMITS[1:]
"""The limits on a hydraulic drive (the force's becomes the drive's
pressure and flow)."""
SPEED_LIMITS = ("max_current", "max_motor_speed") + LIMITS[1:]
"""The limits on an electric drive's speed command (the force's becomes
the motor's current and commanded speed)."""
DRIVE_LIMITS = {"force": LIMITS, "valve": VALVE_LIMITS,
                "speed": SPEED_LIMITS}
"""The limits by the command the tuned controller gives its drive."""
UNITS = {"max_force": "N", "max_pressure": "Pa", "max_flow": "m^3/s",
         "max_current": "A", "max_motor_speed": "rad/s",
         "max_overshoot": "%", "max_settling_time": "s",
         "max_acceleration": "m/s^2", "motion_time": "s"}


@dataclass
class TuningSpec:
    """What ``lift-drake tune`` must achieve (YAML; defaults: the issue's
    example, a 2000 kg payload raised 0.3 -> 1.0 m within 3 s)."""

    name: str = "tuning"
    """A label for the output files."""
    base: str = "A1"
    """The scenario (a named one or a YAML file, relative to the spec's
    folder) that gives the lift, its heights and the simulator."""
    motion_time: float = 3.0
    """s: the plan must bring the platform from h_0 to h_e within it."""
    max_force: float = 2.5e5
    """N: the largest force the actuator delivers; the command must stay
    within it (the actuator saturates there). Force drives only."""
    max_pressure: typing.Optional[float] = None
    """Pa: hydraulic drives: the largest pressure in the cylinder's
    chamber A; None: the relief valve's cracking pressure (or the ideal
    supply's pressure)."""
    max_flow: typing.Optional[float] = None
    """m^3/s: hydraulic drives: the largest flow the valve controller may
    command; None: the pump's flow (or, for an ideal supply, the valve's
    nominal flow)."""
    max_current: typing.Optional[float] = None
    """A: electric drives: the largest motor current; None: the drive's
    ``max_current``."""
    max_motor_speed: typing.Optional[float] = None
    """rad/s: electric drives: the largest motor speed the speed
    controller may command; None: the no-load speed V_max / K_t."""
    max_overshoot: float = 0.5
    """%: (max h - h_e) / h_e, the paper's convention (Tables 8-9)."""
    max_settling_time: float = 1.0
    """s after the motion's end until h stays within ``settling_band``."""
    settling_band: float = 0.01
    """The settling band as a fraction of h_e (1 %: 1 cm at 1 m)."""
    max_acceleration: float = 2.0
    """m/s^2: the largest |h''| of the platform."""
    payload_range: typing.List[float] = field(
        default_factory=lambda: [0.0, 2000.0])
    """kg: [lightest, heaviest] payload the design must hold over."""
    nominal_payload: typing.Optional[float] = None
    """kg: a fixed payload the feedforward assumes whatever the lift
    carries; None: the payload the lift carries (sensed at rest)."""
    actuator_time_constant: float = 0.01
    """s: the actuator's lag (the servo drive's ``time_constant``)."""
    back_calculation_time: float = 0.05
    """s: T_t of the integral's anti-windup."""
    max_evaluations: int = 60
    """The most candidates the optimizer may simulate (each at both
    payloads)."""
    verify_model: str = "plant"
    """The model the winner is checked on besides the minimal model."""

    def validate(self) -> "TuningSpec":
        from lift_drake.outputs import check_name

        check_name("name", self.name)
        for name in DRIVE_ONLY:
            if getattr(self, name) is not None:
                check_positive(name, getattr(self, name))
        for name in ("motion_time", "max_force", "max_overshoot",
                     "max_settling_time", "settling_band",
                     "max_acceleration", "actuator_time_constant",
                     "back_calculation_time"):
            check_positive(name, getattr(self, name))
        if len(self.payload_range) != 2 or not \
                0 <= self.payload_range[0] <= self.payload_range[1]:
            raise UserError(
                f"payload_range = {self.payload_range!r} is invalid: must "
                "be [lightest, heaviest] with 0 <= lightest <= heaviest (kg)")
        if self.nominal_payload is not None:
            check_nonnegative("nominal_payload", self.nominal_payload)
        if not (isinstance(self.max_evaluations, int)
                and 5 <= self.max_evaluations <= MAX_EVALUATIONS):
            raise UserError(f"max_evaluations = {self.max_evaluations!r} is "
                            "invalid: must be a whole number from 5 to "
                            f"{MAX_EVALUATIONS:,}")
        # A candidate's run lasts motion_time + max_settling_time + 1 s,
        # sampled every 2 ms (``_quick``) and at the base's period.
        longest = MAX_RUN_SAMPLES * TUNING_PERIOD - 1.0
        for name in ("motion_time", "max_settling_time"):
            if getattr(self, name) > longest / 2:
                raise UserError(
                    f"{name} = {getattr(self, name)!r} s is invalid: a "
                    f"candidate's run (motion_time + max_settling_time + 1 "
                    f"s) must stay below {longest + 1:g} s; give at most "
                    f"{longest / 2:g} s each")
        from lift_drake.models import MODELS

        MODELS.get(self.verify_model)
        return self



class _DesignSpace:
    """A design's variables to and from the optimizer's unbounded ones:
    logarithms, and a logit for the plan's acceleration fraction (in (0,
    1)); ``BOUNDS`` the range of each field, ``STEPS`` the initial
    simplex's step of each unbounded variable."""

    BOUNDS: tuple = ()
    STEPS: tuple = ()
    LIMITS: tuple = ()
    """The specification's limits that bound its runs."""

    def values(self) -> tuple:
        return tuple(getattr(self, f.name) for f in fields(self))

    def in_bounds(self) -> bool:
        return all(low <= v <= high
                   for v, (low, high) in zip(self.values(), self.BOUNDS))

    @classmethod
    def from_vector(cls, x):
        return cls(*(1.0 / (1.0 + math.exp(-v)) if f.name in _LOGIT
                     else math.exp(v) for f, v in zip(fields(cls), x)))

    def to_vector(self) -> np.ndarray:
        return np.array([math.log(v / (1.0 - v)) if f.name in _LOGIT
                         else math.log(v)
                         for f, v in zip(fields(self), self.values())])


_LOGIT = ("acceleration_fraction",)


@dataclass
class Design(_DesignSpace):
    """One point of the design space of the tracking controller (force
    drives)."""

    natural_frequency: float
    """f_n (Hz) of the loop at theta_e (eq. 74)."""
    damping_ratio: float
    """xi (eq. 75)."""
    integral_frequency: float
    """omega_i (rad/s): k_i = k_c omega_i."""
    acceleration_fraction: float
    """alpha: the plan's acceleration over the spec's limit."""

    BOUNDS = ((0.5, 20.0), (0.3, 5.0), (1e-3, 30.0), (0.05, 1.0))
    """The range of each variable, in field order."""
    STEPS = (math.log(1.5), math.log(1.5), math.log(3.0), 1.0)
    LIMITS = LIMITS

    def describe(self) -> str:
        return (f"f_n = {self.natural_frequency:.4g} Hz, xi = "
                f"{self.damping_ratio:.4g}, omega_i = "
                f"{self.integral_frequency:.4g} rad/s, plan acceleration "
                f"{self.acceleration_fraction:.3f} x the limit")


@dataclass
class ValveDesign(_DesignSpace):
    """One point of the design space of the valve controller (hydraulic
    drives; ``controllers.valve``)."""

    damping_ratio: float
    """zeta_h the pressure feedback gives the hydraulic resonance
    (``valve_tracking.damping_ratio``)."""
    bandwidth_fraction: float
    """k_x / omega_h, the position loop's gain
    (``valve_tracking.bandwidth_fraction``)."""
    acceleration_fraction: float
    """alpha: the plan's acceleration over the spec's limit."""

    BOUNDS = ((0.05, 3.0), (0.01, 1.0), (0.05, 1.0))
    """The range of each variable, in field order: below 0.01 omega_h the
    position loop is slower than any plan the tuner would accept, above
    omega_h it is beyond the valve-controlled cylinder's rule k_x < 2
    zeta_h omega_h for any zeta_h the range allows."""
    STEPS = (math.log(0.5), math.log(0.5), 1.0)
    """The initial simplex steps down: a pressure feedback too strong for
    the spool rings (B1_hydraulic at 0 kg with the controller's default
    zeta_h = 0.5, docs/drives.md)."""
    LIMITS = VALVE_LIMITS

    def describe(self) -> str:
        return (f"pressure feedback for zeta_h = {self.damping_ratio:.4g}, "
                f"position gain {self.bandwidth_fraction:.4g} omega_h, plan "
                f"acceleration {self.acceleration_fraction:.3f} x the limit")


@dataclass
class SpeedDesign(_DesignSpace):
    """One point of the design space of the speed controller (electric
    drives' speed command; ``controllers.speed``)."""

    bandwidth_fraction: float
    """k_x over the speed loop's bandwidth at h_e
    (``speed_tracking.bandwidth_fraction``)."""
    acceleration_fraction: float
    """alpha: the plan's acceleration over the spec's limit."""

    BOUNDS = ((0.005, 0.5), (0.05, 1.0))
    """The range of each variable, in field order: below 0.005 of the
    speed loop the position loop is slower than any plan the tuner would
    accept (N3_electric: 1.4 1/s), above half of it the cascade's loops
    are no longer apart."""
    STEPS = (math.log(0.5), 1.0)
    """The initial simplex steps down: N3_electric's position loop at the
    default tenth of the speed loop rings at 8 Hz (docs/drives.md)."""
    LIMITS = SPEED_LIMITS

    def describe(self) -> str:
        return (f"position gain {self.bandwidth_fraction:.4g} x the speed "
                f"loop's bandwidth, plan acceleration "
                f"{self.acceleration_fraction:.3f} x the limit")


DESIGNS = {"force": Design, "valve": ValveDesign, "speed": SpeedDesign}
"""The design space by the command the tuned controller gives its
drive."""
CONTROLLERS = {"force": "tracking", "valve": "valve_tracking",
               "speed": "speed_tracking"}
DRIVE_ONLY = {"max_pressure": "valve", "max_flow": "valve",
              "max_current": "speed", "max_motor_speed": "speed"}
"""The limits that bound one kind of drive only, and its command."""


@dataclass
class Evaluation:
    """A design's values against the limits at one payload."""

    payload: float
    values: dict
    """limit name -> the run's value (force N, overshoot %, settling s
    after the motion, acceleration m/s^2, plan duration s)."""
    margins: dict
    """limit name -> (limit - value) / limit."""
    failure: str = ""
    """Why the run failed (it diverged, collapsed) or was not finished;
    then every margin is -1e3."""
    checked: bool = True
    """False: the run was stopped by the user's wall-clock budget
    (``--max-wall``) before it ended, so it says nothing either way."""

    @property
    def smallest(self) -> tuple[str, float]:
        """The limit with the smallest margin, and the margin; the motion
        time's counts only when the plan does not fit (it is 0 when the
        plan ends exactly on time)."""
        margins = dict(self.margins)
        if margins.get("motion_time", -1.0) >= 0:
            del margins["motion_time"]
        name = min(margins, key=margins.get)
        return name, margins[name]


def plan_limits(spec: TuningSpec, scenario, fraction: float):
    """The S-curve limits of a design (see the module docstring)."""
    from scipy.optimize import brentq

    from lift_drake.controllers.plans import SCurveLimits, s_curve_plan

    h_0 = scenario.lift.physical.initial_height
    h_e = scenario.lift.physical.final_height
    acceleration = fraction * spec.max_acceleration
    jerk = acceleration / (0.1 * spec.motion_time)

    def duration(speed):
        return s_curve_plan(h_0, h_e, SCurveLimits(
            speed, acceleration, jerk)).end_time()

    # The fastest the limits allow: a speed beyond reach changes nothing.
    top = 2 * math.sqrt(abs(h_e - h_0) * acceleration) + 1.0
    # Aimed a hair inside the motion time, so that the root's tolerance
    # never puts the plan's end past it.
    target = spec.motion_time * (1 - 1e-6)
    speed = top
    if duration(top) < target:
        speed = brentq(lambda v: duration(v) - target, 1e-6, top,
                       xtol=1e-12)
    return SCurveLimits(speed, acceleration, jerk)


def design_scenario(spec: TuningSpec, base, design, payload: float,
                    model: str | None = None):
    """The scenario that runs ``design`` (a ``Design``: the tracking
    controller through a servo of the spec's force limit and lag; a
    ``ValveDesign``: the valve controller on the base's hydraulic drive;
    a ``SpeedDesign``: the speed controller on the base's electric drive)
    with ``payload`` on the lift."""
    kind = next(k for k, cls in DESIGNS.items() if isinstance(design, cls))
    scenario = base.replace(
        name=f"{spec.name}_{payload:g}kg", controller=CONTROLLERS[kind],
        model=model or base.model)
    lift = scenario.lift
    lift.inertia.load_mass = float(payload)
    tracking = scenario.tracking
    tracking.plan = "s_curve"
    tracking.limits = plan_limits(spec, scenario,
                                  design.acceleration_fraction)
    scenario.duration = spec.motion_time + spec.max_settling_time + 1.0
    if kind == "valve":
        scenario.valve_tracking.damping_ratio = design.damping_ratio
        scenario.valve_tracking.bandwidth_fraction = \
            design.bandwidth_fraction
        return scenario.validate()
    if kind == "speed":
        scenario.speed_tracking.position_gain = None
        scenario.speed_tracking.bandwidth_fraction = \
            design.bandwidth_fraction
        return scenario.validate()
    scenario.drive.type = "servo"
    scenario.drive.servo.max_force = spec.max_force
    scenario.drive.servo.time_constant = spec.actuator_time_constant
    lift.control.natural_frequency = design.natural_frequency
    lift.control.damping_ratio = design.damping_ratio
    lift.control.proportional_gain = lift.control.derivative_gain = None
    from lift_drake.design import feedback_gains

    k_c, _ = feedback_gains(lift)
    tracking.integral_gain = k_c * design.integral_frequency
    tracking.back_calculation_time = spec.back_calculation_time
    tracking.model_load_mass = spec.nominal_payload
    return scenario.validate()


def _command(scenario) -> str:
    """The command ``scenario``'s drive takes: 'force', 'valve' or
    'speed' (``design_scenario``'s runs: the tracking, valve or speed
    controller)."""
    from lift_drake.drives import DRIVES

    return DRIVES.get(scenario.drive.type).command_for(scenario)


def limits_of(scenario) -> tuple:
    """The limits that bound a run of ``scenario`` (``DRIVE_LIMITS`` of
    its drive's command)."""
    return DRIVE_LIMITS[_command(scenario)]


def run_values(spec: TuningSpec, result) -> dict:
    """The values the limits bound, from one run."""
    from lift_drake.controllers.tracking import platform_plan
    from lift_drake.metrics import (overshoot, peak_acceleration,
                                    settling_time)

    scenario = result.scenario
    h_e = scenario.lift.physical.final_height
    t, h = result.time, result["h"]
    motion_end = platform_plan(scenario.lift, scenario.tracking).end_time()
    settled = settling_time(t, h, h_e, spec.settling_band)
    values = {
        "max_overshoot": overshoot(h, scenario.start_height, h_e),
        "max_settling_time": (math.inf if math.isnan(settled)
                              else max(0.0, settled - motion_end)),
        "max_acceleration": peak_acceleration(t, result["h_dot"]),
        "motion_time": motion_end,
    }
    kind = _command(scenario)
    if kind == "valve":
        values["max_pressure"] = float(np.max(result["chamber_a_pressure"]))
        values["max_flow"] = float(np.max(np.abs(result["flow_command"])))
    elif kind == "speed":
        values["max_current"] = float(np.max(np.abs(result["current"])))
        values["max_motor_speed"] = float(np.max(np.abs(
            result["control_force"])))
    else:
        values["max_force"] = float(np.max(np.abs(result["control_force"])))
    return {name: values[name] for name in limits_of(scenario)}


def evaluate(spec: TuningSpec, scenario, simulate_fn,
             max_wall: float | None = None, **budget) -> Evaluation:
    """Runs ``scenario`` (within ``max_wall`` s of wall clock, if given;
    ``budget``: ``simulate``'s ``max_step_rate``) and compares it with the
    limits."""
    payload = scenario.lift.inertia.load_mass
    limits = limits_of(scenario)
    try:
        values = run_values(spec, simulate_fn(scenario, max_wall=max_wall,
                                              **budget))
    except OutOfTime as e:
        return Evaluation(payload, {}, {name: -1e3 for name in limits},
                          failure=str(e), checked=False)
    except RunError as e:
        return Evaluation(payload, {}, {name: -1e3 for name in limits},
                          failure=str(e))
    margins = {name: (getattr(spec, name) - values[name])
               / getattr(spec, name) for name in limits}
    margins = {k: (-1e3 if not math.isfinite(v) else v)
               for k, v in margins.items()}
    return Evaluation(payload, values, margins)


def _quick(scenario):
    """The tuner's runs: accuracy 1e-6 and 2 ms output (the margins are
    read to 1e-3; the winner is re-run at the scenario's accuracy). The
    valve and speed controllers' keep the base's integration: the
    hydraulic scenarios' Radau 3 at 1e-5 follows the height as closely as
    Runge-Kutta 5 at 1e-6 in half the time (docs/drives.md), the electric
    one's is Runge-Kutta 5 at 1e-6 already."""
    from pydrake.systems.analysis import SimulatorConfig

    if _command(scenario) != "force":
        return scenario.replace(output_period=TUNING_PERIOD)
    return scenario.replace(
        output_period=TUNING_PERIOD, simulator=SimulatorConfig(
            integration_scheme="runge_kutta5", accuracy=1e-6,
            max_step_size=0.05))


def failed_checks(checked: dict) -> list:
    """(model, Evaluation) of each finished check in ``checked`` (model ->
    Evaluations) that misses the specification (a check the wall-clock
    budget stopped says nothing either way)."""
    return [(model, e) for model, evaluations in checked.items()
            for e in evaluations if e.checked and e.smallest[1] < 0]


@dataclass
class TuningResult:
    spec: TuningSpec
    design: Design
    feasible: bool
    binding: str
    """The limit with the smallest margin (and its payload)."""
    tuned: list
    """Evaluations of the winner on the minimal model (tuning runs)."""
    checked: dict = field(default_factory=dict)
    """model -> Evaluations of the winner at the scenario's accuracy."""
    simulations: int = 0
    simulated_seconds: float = 0.0
    wall_time: float = 0.0
    gains: dict = field(default_factory=dict)
    """k_c (N/m), sigma_c (N s/m), k_i (N/(m s)) and the plan limits."""
    linear: dict = field(default_factory=dict)
    """The tuned loop's linear analysis at the heaviest payload."""
    passed_over: list = field(default_factory=list)
    """The better candidates whose checks failed, each with the check
    that failed (``CHECK_FALLBACKS``): the result is the next best."""

    @property
    def verified(self) -> bool:
        """The specification holds in every check, not only the tuning."""
        return self.feasible and not self.unchecked and all(
            e.smallest[1] >= 0 for evaluations in self.checked.values()
            for e in evaluations)

    @property
    def unchecked(self) -> list[str]:
        """'model at payload' of the checks the wall-clock budget stopped
        before they ended: they say nothing either way."""
        return list(dict.fromkeys(
            f"{model} at {e.payload:g} kg"
            for model, evaluations in self.checked.items()
            for e in evaluations if not e.checked))

    @property
    def fails_a_check(self) -> bool:
        """A finished check (or the tuning) misses the specification."""
        return not self.feasible or bool(failed_checks(self.checked))

    def summary(self) -> dict:
        def evaluation(e):
            return {"payload": e.payload, "values": e.values,
                    "margins": e.margins, "failure": e.failure,
                    "checked": e.checked}

        return {"spec": asdict(self.spec), "design": asdict(self.design),
                "gains": self.gains, "feasible": self.feasible,
                "verified": self.verified, "not_checked": self.unchecked,
                "passed_over": self.passed_over,
                "binding": self.binding,
                "tuning_runs": [evaluation(e) for e in self.tuned],
                "checks": {m: [evaluation(e) for e in es]
                           for m, es in self.checked.items()},
                "linear_analysis": self.linear,
                "simulations": self.simulations,
                "simulated_seconds": self.simulated_seconds,
                "wall_time": self.wall_time}

    def to_text(self) -> str:
        spec = self.spec
        verdict = ("meets the specification" if self.verified else
                   "CANNOT meet the specification" if not self.feasible else
                   "meets it on the minimal model only" if
                   self.fails_a_check else
                   "meets it where checked; NOT CHECKED on "
                   + ", ".join(self.unchecked) + " (the wall-clock budget "
                   "ran out)")
        lines = [f"Tuning {spec.name}: {verdict}; binding limit: "
                 f"{self.binding}",
                 "  " + self.design.describe(),
                 *(["  " + ", ".join(f"{k} = {v:.6g}" for k, v in
                                     self.gains.items())] if self.gains
                   else [])]
        for passed in self.passed_over:
            lines.append(f"  (a better candidate failed its check, passed "
                         f"over: {passed})")
        if self.linear.get("loop_open"):
            lines.append(
                "  linear check at the heaviest payload at rest at h_e: the "
                "valve centred within its overlap leaves the loop open there "
                "(no margins)")
        elif self.linear:
            lines.append(
                f"  linear check at the heaviest payload: phase margin "
                f"{self.linear['phase_margin']:.1f} deg, gain margin x"
                f"{self.linear['gain_margin_low']:.3g} down, delay margin "
                f"{self.linear['delay_margin'] * 1e3:.2f} ms"
                + (" (at rest the drive holds the lift, its brake engaged: "
                   "the held lift's margins)"
                   if self.linear.get("held_at_rest") else ""))
        modes = self.linear.get("oscillations") or []
        if modes:
            lines.append("  its oscillatory modes: " + ", ".join(
                f"{m['frequency']:.4g} Hz (damping ratio "
                f"{m['damping_ratio']:.3g})" for m in modes))
        runs = [(model, e) for model, es in self.checked.items()
                for e in es] or [("minimal (tuning)", e) for e in self.tuned]
        if runs:
            lines.append("  value (margin) at each payload, re-run at the "
                         "scenario's accuracy:")
            lines.append(f"  {'limit':<18s}{'bound':>14s}" + "".join(
                f"{f'{label} {e.payload:g} kg':>24s}" for label, e in runs))
        for name in self.design.LIMITS if runs else ():
            row = f"  {name:<18s}{getattr(spec, name):>8.4g} " \
                  f"{UNITS[name]:<5s}"
            for _, e in runs:
                row += (f"{'not checked':>24s}" if not e.checked else
                        f"{'failed':>24s}" if e.failure else
                        f"{e.values[name]:>14.4g} ({e.margins[name]:+6.1%})")
            lines.append(row)
        for label, e in runs:
            if e.failure:
                lines.append(f"  {label} {e.payload:g} kg "
                             f"{'failed' if e.checked else 'not checked'}: "
                             f"{e.failure}")
        lines.append(f"  {self.simulations} simulations "
                     f"({self.simulated_seconds:.0f} s simulated) in "
                     f"{self.wall_time:.1f} s")
        return "\n".join(lines)


def tune(spec: TuningSpec, folder: Path | str = ".", log=None,
         max_wall: float | None = None) -> TuningResult:
    """Tunes the tracking controller (force drives), the valve
    controller (hydraulic drives) or the speed controller (electric
    drives) and its plan to ``spec`` (see the module
    docstring); ``folder`` resolves a relative ``spec.base``. ``log(count,
    budget, margin, best)`` is told of each candidate: its number, the
    most there can be, its smallest margin and the best so far.
    ``max_wall``: the user's wall-clock budget of each check's run (s;
    None: none; no result depends on the machine's speed otherwise); a
    check it stops is reported as not checked, never as failing."""
    from scipy.optimize import minimize

    from lift_drake.scenario import load_scenario
    from lift_drake.simulation import simulate

    spec.validate()
    start = time.perf_counter()
    base = load_scenario(spec.base, folder)
    kind = _base_command(spec, base)
    if kind == "valve":
        spec = _hydraulic_limits(spec, base)
    elif kind == "speed":
        spec = _electric_limits(spec, base)
    # The check model must take this lift before any tuning is spent.
    base.replace(model=spec.verify_model).validate()
    counters = {"simulations": 0, "seconds": 0.0}

    def counted(scenario, max_wall=None, max_step_rate=None):
        counters["simulations"] += 1
        counters["seconds"] += scenario.duration
        return simulate(scenario, max_wall=max_wall,
                        max_step_rate=max_step_rate)

    def evaluations(design, model="minimal", quick=True):
        runs = []
        for payload in dict.fromkeys(spec.payload_range):   # once if equal
            scenario = design_scenario(spec, base, design, payload, model)
            # The user's budget bounds the checks; the candidates are
            # minimal-model runs bounded by the design's BOUNDS.
            if quick:
                runs.append(evaluate(spec, _quick(scenario), counted,
                                     max_step_rate=CANDIDATE_STEP_RATE))
            else:
                runs.append(evaluate(spec, scenario, counted, max_wall))
        return runs

    if kind == "valve":
        start_design = ValveDesign(base.valve_tracking.damping_ratio,
                                   base.valve_tracking.bandwidth_fraction,
                                   0.5)
    elif kind == "speed":
        from lift_drake.controllers.speed import (position_gain,
                                                  speed_bandwidth)

        start_design = SpeedDesign(
            position_gain(base) / speed_bandwidth(base), 0.5)
    else:
        start_design = Design(base.lift.control.natural_frequency,
                              base.lift.control.damping_ratio, 1.0, 0.5)
    holding, where = _holding_force(spec, base)
    limit, name, unit = spec.max_force, "max_force", "N"
    through = ""
    if kind == "valve":
        area = base.drive.hydraulic.cylinder.area_a
        holding, limit, name, unit = (holding / area, spec.max_pressure,
                                      "max_pressure", "Pa")
        through = " over the bore's area"
    elif kind == "speed":
        # The current that raises it: F r / (eta_f K_t), the stall force's
        # inverse (drives.electric).
        electric = base.drive.electric
        holding, limit, name, unit = (
            holding * electric.screw_ratio / (electric.forward_efficiency
                                              * electric.torque_constant),
            spec.max_current, "max_current", "A")
        through = " through the screw and the motor"
    if holding >= limit:
        return TuningResult(
            spec=spec, design=start_design, feasible=False, tuned=[],
            binding=f"{name}: {holding:.6g} {unit} (eq. 39"
            + through + ") holds the "
            f"heaviest payload at h = {where:g} m, more than the "
            f"{limit:g} {unit} allowed",
            wall_time=time.perf_counter() - start)
    cache = {}

    def objective(x):
        key = tuple(np.round(x, 12))
        design = type(start_design).from_vector(x)
        if not design.in_bounds():
            # Outside the ranges: worse than any run, and more so farther.
            return 1e3 + float(np.sum(np.abs(x)))
        if key not in cache:
            runs = evaluations(design)
            cache[key] = -min(e.smallest[1] for e in runs), runs
            if log is not None:
                log(len(cache), spec.max_evaluations, -cache[key][0],
                    -min(value for value, _ in cache.values()))
        return cache[key][0]

    x0 = start_design.to_vector()
    simplex = np.vstack([x0, x0 + np.diag(start_design.STEPS)])
    minimize(objective, x0, method="Nelder-Mead", options={
        "initial_simplex": simplex, "maxfev": spec.max_evaluations,
        # Margins are read to 1e-3 (2 ms samples, accuracy 1e-6).
        "xatol": 1e-2, "fatol": 1e-3})
    ranked = sorted(cache, key=lambda key: cache[key][0])
    # The best candidate, and while a finished check fails, the next best
    # that met the specification in its tuning runs.
    runners_up = [key for key in ranked[1:] if -cache[key][0] >= 0]
    passed_over, first = [], None
    for key in [ranked[0]] + runners_up[:CHECK_FALLBACKS]:
        design = type(start_design).from_vector(key)
        checked = {model: evaluations(design, model, quick=False)
                   for model in dict.fromkeys(("minimal",
                                               spec.verify_model))}
        failed = failed_checks(checked)
        first = first or (key, design, checked)
        if not failed or -cache[key][0] < 0:
            break
        model, e = failed[0]
        passed_over.append(
            f"{design.describe()}: {e.smallest[0]} on {model} at "
            f"{e.payload:g} kg ({e.margins[e.smallest[0]]:+.1%})")
    else:
        # None of them passes its checks: the best, with its checks.
        key, design, checked = first
        passed_over = []
    best_value, tuned = cache[key]
    worst = min(tuned, key=lambda e: e.smallest[1])
    result = TuningResult(
        spec=spec, design=design, feasible=-best_value >= 0,
        binding=f"{worst.smallest[0]} at {worst.payload:g} kg", tuned=tuned,
        checked=checked, passed_over=passed_over)
    scenario = design_scenario(spec, base, design, spec.payload_range[1])
    result.gains = _gains(scenario)
    try:
        from lift_drake.analysis import analyze_loop

        ideal = scenario.replace(model="minimal")
        if kind == "force":
            ideal.drive.type = "force"
        loop = analyze_loop(ideal, along_run=False)
        result.linear = {"phase_margin": loop.phase_margin,
                         "gain_margin_low": loop.gain_margin_low,
                         "delay_margin": loop.delay_margin,
                         "poles": loop.summary()["poles"],
                         "oscillations": loop.summary()["oscillations"],
                         "loop_open": loop.loop_open,
                         "held_at_rest": loop.held_at_rest}
    except UserError:
        pass
    result.simulations = counters["simulations"]
    result.simulated_seconds = counters["seconds"]
    result.wall_time = time.perf_counter() - start
    return result


def _base_command(spec: TuningSpec, base) -> str:
    """The command of ``base``'s drive that the tuned controller gives:
    'valve' (the valve controller on its hydraulic drive), 'speed' (the
    speed controller on its electric drive) or 'force' (the tracking
    controller through a servo in the place of its force drive); an
    electric drive's current command, and a limit or a setting the drive
    does not have, are refused in one line."""
    from lift_drake.drives import DRIVES

    kind = _command(base)
    if kind not in DESIGNS:
        raise UserError(
            f"base = {spec.base!r} has drive {base.drive.type!r} "
            f"(command: {kind}): tune designs the tracking controller on a "
            "force drive, the valve controller on a hydraulic drive or the "
            "speed controller on an electric drive's speed command "
            "(drive.electric.command: speed)")
    if kind != "force" and spec.nominal_payload is not None:
        raise UserError(
            f"nominal_payload = {spec.nominal_payload!r} is invalid for "
            f"base = {spec.base!r} (drive {base.drive.type!r}): the "
            f"{CONTROLLERS[kind]} controller has no force feedforward of a "
            "payload; leave it out")
    for name, command in DRIVE_ONLY.items():
        if getattr(spec, name) is not None and command != kind:
            bounded = ", ".join(DRIVES.names(
                where=lambda d: d.command_kind == command))
            raise UserError(
                f"{name} = {getattr(spec, name)!r} is invalid for base = "
                f"{spec.base!r} (drive {base.drive.type!r}): it bounds the "
                f"{bounded} drive"
                + ("; a force drive is bounded by max_force"
                   if kind == "force" else ""))
    return kind


def _hydraulic_limits(spec: TuningSpec, base) -> TuningSpec:
    """``spec`` with its pressure and flow limits resolved for the base's
    hydraulic drive (their defaults: the relief's cracking pressure or the
    ideal supply's, the pump's flow or the valve's nominal flow); a
    pressure limit above what the supply can give is refused."""
    from dataclasses import replace

    supply = base.drive.hydraulic.supply
    pump = supply.type == "pump"
    highest = supply.highest_pressure
    pressure = highest if spec.max_pressure is None else spec.max_pressure
    if pressure > highest:
        raise UserError(
            f"max_pressure = {pressure!r} Pa is invalid for base = "
            f"{spec.base!r}: its supply gives at most {highest:g} Pa ("
            + ("the relief's cracking pressure" if pump else
               "the ideal supply's pressure") + ")")
    flow = spec.max_flow if spec.max_flow is not None else (
        supply.pump_flow if pump else base.drive.hydraulic.valve.nominal_flow)
    return replace(spec, max_pressure=pressure, max_flow=flow)


def _electric_limits(spec: TuningSpec, base) -> TuningSpec:
    """``spec`` with its current and speed limits resolved for the base's
    electric drive (their defaults: its I_max, its no-load speed V_max /
    K_t); a current limit above I_max is refused (the inverter clamps
    there)."""
    from dataclasses import replace

    electric = base.drive.electric
    current = (electric.max_current if spec.max_current is None
               else spec.max_current)
    if current > electric.max_current:
        raise UserError(
            f"max_current = {current!r} A is invalid for base = "
            f"{spec.base!r}: its drive gives at most {electric.max_current:g}"
            " A (drive.electric.max_current)")
    speed = (electric.max_voltage / electric.torque_constant
             if spec.max_motor_speed is None else spec.max_motor_speed)
    return replace(spec, max_current=current, max_motor_speed=speed)


def _gains(scenario) -> dict:
    """The tuned controller's gains and the plan's limits (``scenario``
    at the heaviest payload)."""
    limits = scenario.tracking.limits
    plan = {"plan_speed": limits.max_speed,
            "plan_acceleration": limits.max_acceleration,
            "plan_jerk": limits.max_jerk}
    kind = _command(scenario)
    if kind == "valve":
        from lift_drake.controllers.valve import valve_gains

        k_x, k_p = valve_gains(scenario)
        return {"k_x": k_x, "k_p": k_p, **plan}
    if kind == "speed":
        from lift_drake.controllers.speed import position_gain

        return {"k_x": position_gain(scenario), **plan}
    from lift_drake.design import feedback_gains

    k_c, sigma_c = feedback_gains(scenario.lift)
    return {"k_c": k_c, "sigma_c": sigma_c,
            "k_i": scenario.tracking.integral_gain, **plan}


def _holding_force(spec: TuningSpec, base) -> tuple[float, float]:
    """(largest |F| of eq. 39 for the heaviest payload over h_0 .. h_e,
    the height where it is)."""
    from lift_drake.design import peak_holding_force

    lift = base.replace().lift
    lift.inertia.load_mass = spec.payload_range[1]
    return peak_holding_force(lift, lift.physical.initial_height,
                              lift.physical.final_height)


def tuned_scenario(result: TuningResult, folder: Path | str = "."):
    """The winner as a scenario (at the heaviest payload) for
    ``lift-drake run``."""
    from lift_drake.scenario import load_scenario

    base = load_scenario(result.spec.base, folder)
    scenario = design_scenario(result.spec, base, result.design,
                               result.spec.payload_range[1])
    scenario.name = f"{result.spec.name}_tuned"
    scenario.description = (
        f"tuned by lift-drake tune to {result.spec.name} "
        f"({'feasible' if result.feasible else 'best compromise'}), at the "
        "heaviest payload")
    return scenario


def load_spec(name_or_path) -> tuple[TuningSpec, Path]:
    """A TuningSpec from a YAML file or a shipped one by name, and the
    folder its relative paths start from."""
    from lift_drake.io import load_named_yaml
    from lift_drake.paths import SCENARIO_DIR

    spec, path = load_named_yaml(TuningSpec, name_or_path,
                                 SCENARIO_DIR / "specs", "specification")
    return spec.validate(), path.parent


def write_tuning(result: TuningResult, folder, spec_folder=".") -> list:
    """Writes ``<name>_tuned.yaml`` (a scenario), ``<name>_tuning.json``
    and ``<name>_tuning.txt``, published together into the output folder
    ``folder`` (``lift_drake.outputs``)."""
    from pydrake.common.yaml import yaml_dump_typed

    from lift_drake.outputs import publish
    from lift_drake.scenario import Scenario

    name = result.spec.name
    scenario = tuned_scenario(result, spec_folder)
    with publish(folder, "tuning") as staging:
        staging.write_text(f"{name}_tuned.yaml",
                           "# " + result.to_text().splitlines()[0] + "\n"
                           + yaml_dump_typed(scenario, defaults=Scenario()))
        staging.write_text(f"{name}_tuning.json", json.dumps(
            result.summary(), indent=2, default=_json_number))
        staging.write_text(f"{name}_tuning.txt", result.to_text() + "\n")
    return staging.published()


def _json_number(value):
    return float(value)
