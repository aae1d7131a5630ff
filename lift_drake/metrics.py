"""Controller performance metrics with the paper's conventions (Tables 8, 9;
docs/modeling.md).

For a response y(t) with final (target) value y_e:

* maximum overshoot = (max y - y_e) / y_e x 100 %;
* rise time = t(y first reaches 0.9 y_e) - t(y first reaches 0.1 y_e), both
  levels measured from zero (here h(0) = 0.3 m is already above 0.1 h_e, so
  the first crossing is t = 0);
* settling time = the last time |y - y_e| > 0.05 y_e;
* steady-state error = |y(T_s) - y_e| at the end of the run.

A lift also lowers (h_e below h_0). The paper defines its metrics for a
raise only; for a descent they are mirrored about the travel:

* rise time: the fall time, the time from 10 % to 90 % of the travel
  (h_0 - h_e), first passages (``travel_time``);
* maximum overshoot: how far the platform goes below h_e,
  (h_e - min y) / y_e x 100 %;
* settling time and steady-state error: as for a raise (the band is
  5 % of h_e either way).

Crossing times are interpolated linearly between samples.
"""

import math
from dataclasses import asdict, dataclass, field

import numpy as np


def _first_reach(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First time y >= level (interpolated); NaN if never."""
    above = np.nonzero(y >= level)[0]
    if above.size == 0:
        return math.nan
    k = above[0]
    if k == 0:
        return float(t[0])
    t0, t1, y0, y1 = t[k - 1], t[k], y[k - 1], y[k]
    return float(t0 + (level - y0) * (t1 - t0) / (y1 - y0))


def rise_time(t, y, final_value) -> float:
    """t(0.9 y_e) - t(0.1 y_e), levels from zero; NaN if 0.9 y_e is never
    reached."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    return _first_reach(t, y, 0.9 * final_value) - \
        _first_reach(t, y, 0.1 * final_value)


def maximum_overshoot(y, final_value) -> float:
    """(max y - y_e) / y_e x 100 (%); negative if y never reaches y_e."""
    return float((np.max(y) - final_value) / final_value * 100.0)


def travel_time(t, y, start: float, final: float, low: float = 0.1,
                high: float = 0.9) -> float:
    """The time from the first passage of y through start + low (final -
    start) to its first passage through start + high (final - start), in
    either direction (the fall time of a descent); NaN if never."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    sign = 1.0 if final >= start else -1.0
    travel = final - start
    return _first_reach(t, sign * y, sign * (start + high * travel)) - \
        _first_reach(t, sign * y, sign * (start + low * travel))


def overshoot(y, start: float, final: float) -> float:
    """The maximum overshoot (%) of a motion from ``start`` to ``final``:
    the paper's past y_e for a raise, below y_e for a descent, both in
    percent of y_e (the module docstring)."""
    if final >= start:
        return maximum_overshoot(y, final)
    return float((final - np.min(y)) / final * 100.0)


def settling_time(t, y, final_value, band: float = 0.05) -> float:
    """The last time |y - y_e| > band |y_e| (interpolated into the band);
    0 if y never leaves the band; NaN if it is outside at the end."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    tolerance = band * abs(final_value)
    outside = np.nonzero(np.abs(y - final_value) > tolerance)[0]
    if outside.size == 0:
        return float(t[0])
    k = outside[-1]
    if k == len(t) - 1:
        return math.nan
    # Interpolate where |y - y_e| meets the band between samples k, k + 1.
    e0, e1 = abs(y[k] - final_value), abs(y[k + 1] - final_value)
    return float(t[k] + (e0 - tolerance) * (t[k + 1] - t[k]) / (e0 - e1))


def peak_acceleration(t, speed) -> float:
    """max |y''| from samples of y' (central differences, one-sided at
    the ends)."""
    return float(np.max(np.abs(np.gradient(speed, t))))


def steady_state_error(y, final_value) -> float:
    """|y(T_s) - y_e|."""
    return float(abs(y[-1] - final_value))


@dataclass
class RunMetrics:
    """Tables 8-9 for one run, plus what a designer also wants to know."""

    scenario: str
    model: str
    rise_time: float
    """s."""
    maximum_overshoot: float
    """%."""
    settling_time: float
    """s (NaN: not settled by T_s)."""
    steady_state_error: float
    """m."""
    computational_time: float
    """s of wall clock in the simulation."""
    peak_control_force: float
    """max |F_c| (N): the force applied to the lift (the drive's output;
    with the ideal force drive, the controller's command)."""
    max_constraint_violation: float | None = None
    """m; plant only."""
    descent: bool = False
    """The run lowers the platform (h_e below the start): rise_time is then
    the fall time over 10-90 % of the travel and maximum_overshoot how far
    it goes below h_e (the module docstring)."""
    faults: list = field(default_factory=list)
    """One ``FaultMetrics`` per fault of the scenario (``faults``)."""
    chassis: "ChassisMetrics | None" = None
    """A run on wheels (``stability.on_wheels``): how near it came to
    tipping (``chassis_metrics``); None: the base welded."""

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class FaultMetrics:
    """What a fault did to the platform (``fault_metrics``)."""

    type: str
    time: float
    """s: when it happened."""
    height_at_fault: float
    """m."""
    height_lost: float
    """m: the height at the fault less the lowest after it (0: it held or
    rose)."""
    peak_descent_speed: float
    """m/s: the fastest the platform went down after the fault (0: never)."""
    final_descent_speed: float
    """m/s: how fast it was going down at the end of the run."""


def fault_metrics(result) -> list:
    """For each fault the run's scenario has (``Scenario.faults``) within
    the run: the height it happened at, the height lost and the descent
    speeds after it (a hose burst without load holding: how far and how
    fast the platform falls)."""
    t, h, h_dot = result.time, result["h"], result["h_dot"]
    found = []
    for fault in result.scenario.faults:
        after = t >= fault.time
        if not after.any():
            continue
        start = int(np.argmax(after))
        found.append(FaultMetrics(
            type=fault.type, time=fault.time,
            height_at_fault=float(h[start]),
            height_lost=float(max(0.0, h[start] - h[start:].min())),
            peak_descent_speed=float(max(0.0, -h_dot[start:].min())),
            final_descent_speed=float(max(0.0, -h_dot[-1]))))
    return found


@dataclass
class ChassisMetrics:
    """How near a run on wheels came to tipping (``chassis_metrics``)."""

    smallest_reaction: float
    """N: the smallest wheel reaction of the run (0: a wheel lifted)."""
    smallest_reaction_wheel: str
    smallest_reaction_time: float
    """s."""
    first_lift_off: float | None
    """s: when a wheel first left the ground (None: never)."""
    largest_tilt: float
    """deg: the chassis's largest tilt from the vertical."""
    smallest_tip_margin: float
    """m: the centre of gravity's least distance inside the tipping
    lines."""


def chassis_metrics(result) -> ChassisMetrics | None:
    """The ``ChassisMetrics`` of a run that recorded the chassis
    (``lift_drake.chassis``), else None."""
    reactions = result.signal("wheel_reactions")
    if reactions is None:
        return None
    k, wheel = np.unravel_index(np.argmin(reactions), reactions.shape)
    off = np.flatnonzero((reactions <= 0).any(axis=1))
    return ChassisMetrics(
        smallest_reaction=float(reactions[k, wheel]),
        smallest_reaction_wheel=result.signal_columns["wheel_reactions"][
            wheel],
        smallest_reaction_time=float(result.time[k]),
        first_lift_off=float(result.time[off[0]]) if off.size else None,
        largest_tilt=float(np.degrees(result.signal("chassis_tilt").max())),
        smallest_tip_margin=float(result.signal("tip_margin").min()))


def run_metrics(result) -> RunMetrics:
    """The metrics of a ``RunResult`` for the platform height h, target
    h_e = lift.physical.final_height, from the run's start height (a
    descent's mirrored: the module docstring)."""
    h_e = result.scenario.lift.physical.final_height
    start = result.scenario.start_height
    t, h = result.time, result["h"]
    violation = result.constraint_violation
    descent = h_e < start
    return RunMetrics(
        scenario=result.scenario.name, model=result.scenario.model,
        rise_time=(travel_time(t, h, start, h_e) if descent
                   else rise_time(t, h, h_e)),
        maximum_overshoot=overshoot(h, start, h_e),
        descent=descent,
        settling_time=settling_time(t, h, h_e),
        steady_state_error=steady_state_error(h, h_e),
        computational_time=result.wall_time,
        peak_control_force=float(np.max(np.abs(result.lift_force))),
        faults=fault_metrics(result),
        chassis=chassis_metrics(result),
        max_constraint_violation=(None if violation is None
                                  else float(np.max(violation))))


@dataclass
class MotionMetrics:
    """What a motion asks of the actuator and gives the payload (the
    controller comparison in docs/guide/scenarios.md)."""

    rise_time: float
    """s (the paper's convention, above)."""
    maximum_overshoot: float
    """%."""
    settling_time: float
    """s, 5 % band."""
    peak_force: float
    """max |F| applied to the lift (N): the actuator's output when the
    scenario has an actuator model, else the controller's command."""
    peak_force_rate: float
    """max |dF/dt| (N/s) of that force, from its samples."""
    peak_acceleration: float
    """max |h''| (m/s^2) of the platform, from the samples of h'."""
    rms_tracking_error: float
    """RMS of h - h_ref(t) (m) over the run, h_ref the given plan."""
    actuator_energy: float
    """The actuator's absolute mechanical work, integral of |F s'| dt (J)."""

    def as_dict(self) -> dict:
        return asdict(self)


def motion_metrics(result, plan) -> MotionMetrics:
    """The MotionMetrics of a ``RunResult`` against the platform ``plan``
    (a ``PiecewisePolynomial`` h_ref(t), held at its end value after it)."""
    t, h = result.time, result["h"]
    h_e = result.scenario.lift.physical.final_height
    force = result.lift_force
    end = plan.end_time()
    reference = np.array([plan.value(min(max(time, plan.start_time()),
                                         end))[0, 0] for time in t])
    power = np.abs(force * result["actuator_speed"])
    start = result.scenario.start_height
    return MotionMetrics(
        rise_time=(travel_time(t, h, start, h_e) if h_e < start
                   else rise_time(t, h, h_e)),
        maximum_overshoot=overshoot(h, start, h_e),
        settling_time=settling_time(t, h, h_e),
        peak_force=float(np.max(np.abs(force))),
        peak_force_rate=float(np.max(np.abs(np.gradient(force, t)))),
        peak_acceleration=peak_acceleration(t, result["h_dot"]),
        rms_tracking_error=float(np.sqrt(np.mean((h - reference)**2))),
        actuator_energy=float(np.sum(0.5 * (power[1:] + power[:-1])
                                     * np.diff(t))))
