"""Running a scenario and holding what it produced.

``simulate(scenario)`` builds the closed loop (or reuses one), runs it for
T_s and returns a ``RunResult``: every recorded signal at every output
sample (``diagram.build_diagram`` says which and how), and the wall times of
the build, of the simulation itself (the paper's "computational time") and
of the recording. ``simulate_many`` runs a list of scenarios on several
processes.

Linear algebra runs on one BLAS thread inside ``simulate``: the models'
matrices are small (the redundant model's are at most 125 x 125), and
OpenBLAS's threads only add synchronization to them (a 2 s redundant-model
run took 10-27 s with the default threading on 2 cores, 2.2 s with one).
"""

import io
import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from lift_drake.diagram import LiftDiagram, build_diagram
from lift_drake.drives import DRIVES
from lift_drake.errors import OutOfTime, RunError, Tipped, UserError
from lift_drake.interlocks import SENSOR_PERIOD, Interlocks
from lift_drake.io import write_text_atomic
from lift_drake.models import MODELS
from lift_drake.parameters import check_positive
from lift_drake.scenario import STEP_RECORDED_SCHEMES, Scenario

FORCE_NAMES = ("feedforward_force", "feedback_force", "control_force")
"""The paper controller's force columns (Figures 7 and 11)."""


_THREADPOOLS = []
"""The process's threadpoolctl controller, made once: finding the loaded
BLAS libraries costs ~1 ms, a thirtieth of a minimal-model sweep case."""


@contextmanager
def single_blas_thread():
    """numpy's and scipy's BLAS limited to one thread inside the block
    (threadpoolctl)."""
    if not _THREADPOOLS:
        import importlib

        from threadpoolctl import ThreadpoolController

        importlib.import_module("scipy.linalg")   # its BLAS: before the scan
        _THREADPOOLS.append(ThreadpoolController())
    with _THREADPOOLS[0].limit(limits=1, user_api="blas"):
        yield


@dataclass
class RunResult:
    """Time histories of one run, sampled every ``output_period``."""

    scenario: Scenario
    time: np.ndarray
    signals: dict
    """Signal name -> (N, k) array, in recording order (``build_diagram``):
    lift_state, actuator_state, the model's extra outputs, the controller's
    logged outputs and control_force."""
    signal_columns: dict
    """Signal name -> its k column names."""
    wall_time: float
    """Wall-clock seconds of the simulation itself: the discrete plant's
    stepping, or the continuous models' integration."""
    record_time: float = 0.0
    """Wall-clock seconds spent recording after the simulation (evaluating
    the outputs at the samples)."""
    build_time: float = 0.0
    """Wall-clock seconds building the diagram (0 when one was reused)."""
    events: list = field(default_factory=list)
    """What happened in the run, one line each with its time: the safety
    functions' cutouts (``lift_drake.interlocks``), the ground giving way
    under a wheel (``LiftModel.timed_events``)."""
    statistics: dict = field(default_factory=dict)
    """The model's ``run_statistics`` (e.g. the continuous plant's closure
    residual of the integrator's states) and, for the continuous models,
    the integrator's ``derivative_evaluations`` and ``steps``."""

    @property
    def total_time(self) -> float:
        """The whole ``simulate()``: build + simulation + recording."""
        return self.build_time + self.wall_time + self.record_time

    def signal(self, name: str) -> np.ndarray | None:
        return self.signals.get(name)

    def warnings(self) -> list[str]:
        """What the run did that is legal but probably not meant: a peak
        force far beyond the force that holds the lift (and why the
        paper's controller gives one), or beyond any plausible actuator
        (``scenario.PEAK_TO_HOLDING``, ``scenario.PLAUSIBLE_FORCE``)."""
        from lift_drake.design import peak_holding_force
        from lift_drake.scenario import PEAK_TO_HOLDING, PLAUSIBLE_FORCE

        scenario = self.scenario
        notes = []
        peak = float(np.max(np.abs(self.lift_force)))
        holding, _ = peak_holding_force(scenario.lift, scenario.start_height,
                                        scenario.lift.physical.final_height)
        if peak > PEAK_TO_HOLDING * holding:
            note = (f"the peak actuator force {peak:.4g} N is "
                    f"{peak / holding:.3g} times the largest force that "
                    f"holds the lift on its travel ({holding:.4g} N, eq. 39)")
            from lift_drake.controllers import CONTROLLERS

            advice = CONTROLLERS.get(scenario.controller).peak_force_advice
            notes.append(note + (f": {advice}" if advice else ""))
        if peak > PLAUSIBLE_FORCE:
            notes.append(f"the peak actuator force {peak:.4g} N is beyond "
                         f"{PLAUSIBLE_FORCE:g} N, more than a scissor lift's "
                         "actuator plausibly delivers")
        return notes

    @property
    def lift_state(self) -> np.ndarray:
        """(N, 6): theta, theta', h, h', s, s' (LIFT_STATE_NAMES)."""
        return self.signals["lift_state"]

    @property
    def forces(self) -> np.ndarray:
        """(N, 3): F_FF, F_FB, F_c (N), FORCE_NAMES."""
        return np.column_stack([self[name] for name in FORCE_NAMES])

    @property
    def constraint_violation(self) -> np.ndarray | None:
        """(N,): the largest ball-constraint violation (m); models with
        closures only."""
        value = self.signals.get("constraint_violation")
        return None if value is None else value[:, 0]

    @property
    def lift_force(self) -> np.ndarray:
        """(N,): the force applied to the lift (N): the actuator model's
        output when the scenario has one, else the controller's command."""
        name = "applied_force" if "applied_force" in self.signals \
            else "control_force"
        return self.signals[name][:, 0]

    @property
    def platform_tilt(self) -> np.ndarray | None:
        """(N,): the platform's largest of |roll|, |pitch| (rad)."""
        value = self.signals.get("platform_tilt")
        return None if value is None else value[:, 0]

    def __getitem__(self, name: str) -> np.ndarray:
        """A column by name: 't' or any column of a signal."""
        if name == "t":
            return self.time
        for signal, columns in self.signal_columns.items():
            if name in columns:
                return self.signals[signal][:, columns.index(name)]
        raise KeyError(f"no column {name!r} in this run")

    @property
    def columns(self) -> list[str]:
        return ["t", *(c for columns in self.signal_columns.values()
                       for c in columns)]

    def to_csv_text(self) -> str:
        table = np.column_stack([self.time, *self.signals.values()])
        buffer = io.StringIO()
        np.savetxt(buffer, table, delimiter=",", fmt="%.12g",
                   header=",".join(self.columns), comments="")
        return buffer.getvalue()

    def write_csv(self, filename) -> None:
        """Writes the time histories as CSV (atomically)."""
        write_text_atomic(filename, self.to_csv_text())


STABILITY_FRACTION = 0.85
"""Fraction of an explicit Runge-Kutta method's stability limit that
``stable_step`` allows."""
STABILITY_INTERVALS = {"explicit_euler": 2.0, "semi_explicit_euler": 2.0,
                       "runge_kutta2": 2.0, "runge_kutta3": 2.5,
                       "runge_kutta5": 3.3, "bogacki_shampine3": 2.5}
"""Length of the real stability interval of Drake's explicit schemes."""


def stable_step(scenario: Scenario) -> float:
    """The largest step an explicit integrator can take stably on the
    closed loop: ``STABILITY_FRACTION`` of its stability interval over the
    fastest pole of the loop linearized at theta_e (eqs. 68-71) with the
    controller's gains (``LiftController.linear_gains``). Error control
    alone would find this limit too, by rejecting the steps that cross it;
    capping the step there avoids those rejections (a fifth of the
    derivative evaluations of case B1 on the redundant model). Implicit
    schemes and unknown ones: no cap (inf)."""
    interval = STABILITY_INTERVALS.get(scenario.simulator.integration_scheme)
    if interval is None:
        return math.inf
    fastest = np.max(np.abs(scenario.loop_poles()))
    # The drive's own fastest mode (a servo's lag, a valve's spool).
    fastest = max(fastest, DRIVES.get(scenario.drive.type).fastest_rate(
        scenario))
    return STABILITY_FRACTION * interval / fastest


REFERENCE_STEP = 0.0239
"""The step cap of case B1's defaults (stable_step of RK5 on its loop):
the step at which the models' ``expected_cost`` was measured."""


def friction_rate(scenario: Scenario) -> float:
    """1/s: how fast the guides' regularized Coulomb friction damps the
    lift near rest, where its slope is steepest: 4 F_C / eps on the
    rollers' speed (``parameters.Friction``), reflected to theta over the
    equivalent inertia at h_0 (eq. 48); 0 without friction. An explicit
    integrator's step must stay below its stability interval over it
    whenever the lift is near rest."""
    from lift_drake.design import equivalent_inertia

    lift = scenario.lift
    friction = lift.friction
    if friction.coulomb <= 0:
        return 0.0
    theta = lift.theta_of_height(scenario.start_height)
    lever = lift.L * math.sin(theta)          # ds/dtheta of the rollers
    return (4 * friction.coulomb / friction.regularization * lever**2
            / equivalent_inertia(lift, theta))


def estimated_step(scenario: Scenario) -> float:
    """The step (s) a continuous model's explicit integrator can take on
    the run's stiffest part: its step cap (``stable_step``,
    max_step_size) or, near rest, the guide friction's stability limit
    (``friction_rate``)."""
    cap = min(scenario.simulator.max_step_size, stable_step(scenario))
    interval = STABILITY_INTERVALS.get(scenario.simulator.integration_scheme)
    rate = friction_rate(scenario)
    if interval is not None and rate > 0:
        cap = min(cap, STABILITY_FRACTION * interval / rate)
    return cap


def estimate_wall_time(scenario: Scenario) -> float:
    """A rough wall-clock estimate of a run (s), before it starts: the
    model's measured cost per simulated second at case B1's settings,
    scaled by how much shorter its steps will be (the plant's time step;
    a continuous model's ``estimated_step``)."""
    model = MODELS.get(scenario.model)
    if model.is_discrete:
        factor = 1e-3 / scenario.plant.time_step
    else:
        factor = max(1.0, REFERENCE_STEP / estimated_step(scenario))
    return model.expected_cost * factor * scenario.duration


STIFF_STEPS = 1e6
"""Steps above which a run is called stiff and its cause named."""


def stiffness_note(scenario: Scenario) -> str | None:
    """Why a run needs more than STIFF_STEPS steps, if it does: the fastest
    mode against the integrator (the loop's fastest pole from the
    feedback gains, the actuator's lag, the guide friction's
    regularization, or the plant's time step), with what to change."""
    model = MODELS.get(scenario.model)
    duration = scenario.duration
    if model.is_discrete:
        steps = duration / scenario.plant.time_step
        if steps <= STIFF_STEPS:
            return None
        return (f"plant.time_step = {scenario.plant.time_step:g} s means "
                f"{steps:.3g} steps for {duration:g} s: the SAP plant's "
                "default 1e-3 s meets the paper's accuracy")
    step = estimated_step(scenario)
    steps = duration / step
    if steps <= STIFF_STEPS:
        return None
    poles = scenario.loop_poles()
    fastest = poles[int(np.argmax(np.abs(poles)))]
    from lift_drake.drives import DRIVES

    causes = {"the loop's fastest pole": abs(fastest),
              "the drive's fastest mode": DRIVES.get(
                  scenario.drive.type).fastest_rate(scenario),
              "the guide friction's regularization": friction_rate(scenario)}
    cause = max(causes, key=causes.get)
    rate = causes[cause]
    lift = scenario.lift
    # A stiff decay is what an implicit scheme takes in long steps; a
    # fast oscillation it must resolve all the same.
    implicit = (", or an implicit scheme (simulator.integration_scheme: "
                "radau3)")
    if cause == "the loop's fastest pole":
        from lift_drake.controllers import CONTROLLERS
        from lift_drake.design import design_gains

        k_c, sigma_c = CONTROLLERS.get(scenario.controller).linear_gains(
            lift)
        damping = -fastest.real / abs(fastest)
        designed = design_gains(lift, lift.control.natural_frequency,
                                lift.control.damping_ratio)
        why = (f"{cause}, {rate:.4g} rad/s (damping ratio {damping:.2g}), "
               f"from k_c = {k_c:.4g} N/m and sigma_c = {sigma_c:.4g} N s/m "
               f"(the design of eqs. 72-75 for f_n = "
               f"{lift.control.natural_frequency:g} Hz gives k_c = "
               f"{designed[0]:.4g} N/m): lower the gains")
        if damping < 0.7:
            why += ("; while this mode rings, error control takes still "
                    "shorter steps to resolve it")
            implicit = ""
    elif cause == "the drive's fastest mode":
        why = (f"{cause}, {rate:.4g} 1/s (drive.{scenario.drive.type}): a "
               "slower drive")
    else:
        why = (f"{cause}, {rate:.4g} 1/s near rest (4 F_C / eps = "
               f"{4 * lift.friction.coulomb / lift.friction.regularization:.4g}"
               " N s/m on the rollers): a wider friction.regularization")
    return (f"the run is stiff: {steps:.3g} steps of at most {step:.3g} s "
            f"for {duration:g} s because of {why}{implicit}")



def output_times(scenario: Scenario) -> np.ndarray:
    """0, Delta t, 2 Delta t, ... up to T_s (Table 7)."""
    n = int(np.floor(scenario.duration / scenario.output_period + 1e-9))
    return np.arange(n + 1) * scenario.output_period


def _record_dense(lift_diagram: LiftDiagram, context, trajectory,
                  times: np.ndarray) -> dict:
    """Every signal at ``times``: the diagram's ``recorded`` port evaluated
    on ``context`` set to each time and to the dense output's state then,
    or, when every signal is batched (``LiftDiagram.records_state``), the
    model's and the drive's states read off the dense output directly;
    then the model's, the drive's and the controller's batched signals,
    all samples at once."""
    states = trajectory.vector_values(times)
    indices = lift_diagram.state_indices
    if lift_diagram.records_state:
        values = lift_diagram.model.state_of_continuous(
            states[indices["model"]].T)
    else:
        port = lift_diagram.diagram.GetOutputPort("recorded")
        values = np.empty((len(times), port.size()))
        for k, t in enumerate(times):
            # Set through the context, not a vector fetched once: Drake
            # invalidates the cached outputs when the state is set (one
            # call for both: each costs 1.5 us, a case of a sweep has
            # 1,001).
            context.SetTimeAndContinuousState(t, states[:, k])
            values[k] = port.Eval(context)
    signals, start = {}, 0
    for signal in lift_diagram.signals:
        if signal.name in lift_diagram.batched \
                or signal.name in lift_diagram.controller_batched \
                or signal.name in lift_diagram.drive_batched:
            continue
        width = len(signal.columns)
        signals[signal.name] = values[:, start:start + width]
        start += width
    if lift_diagram.batched:
        batch = lift_diagram.model.batch_outputs(values[:, start:])
        signals.update({name: batch[name] for name in lift_diagram.batched})
    drive = lift_diagram.drive
    if drive.batch_reads_command:     # the controller's outputs first
        _add_controller_batch(lift_diagram, context, times, signals)
    if lift_diagram.drive_batched:
        batch = drive.batch_outputs(
            context, states[indices["drive"]].T, signals["actuator_state"],
            lift_diagram.drive_command(times,
                                       signals["control_force"][:, 0])
            if drive.batch_reads_command else None)
        signals.update({s.name: batch[s.port.get_name()]
                        for s in lift_diagram.signals
                        if s.name in lift_diagram.drive_batched})
    _add_controller_batch(lift_diagram, context, times, signals)
    return _in_order(lift_diagram, signals)


def _add_controller_batch(lift_diagram: LiftDiagram, context, times,
                          signals: dict) -> None:
    """Adds the controller's batched signals not in ``signals`` yet,
    computed from the times and the recorded signals."""
    missing = [name for name in lift_diagram.controller_batched
               if name not in signals]
    if missing:
        batch = lift_diagram.controller.batch_outputs(context, times,
                                                      signals)
        signals.update({name: batch[name] for name in missing})


def _in_order(lift_diagram: LiftDiagram, signals: dict) -> dict:
    """``signals`` in recording order."""
    return {signal.name: signals[signal.name]
            for signal in lift_diagram.signals}


def _held_samples(lift_diagram: LiftDiagram, context, log) -> tuple:
    """(sample times, states) of a discrete model whose state is logged at
    its steps (``LiftDiagram.state_period``), what a logger at each sample
    would have read: the state the steps before the sample left (a
    logger publishes at a time before the updates due then), that is the
    one logged at the first step at or after the sample (or, past the
    last, the context's: the run's end)."""
    reached = context.get_time()
    times = output_times(lift_diagram.scenario)
    times = times[times <= reached + 1e-12]
    step_times = log.sample_times()
    states = np.column_stack([log.data(), lift_diagram.model.GetOutputPort(
        "state").Eval(lift_diagram.model.GetMyContextFromRoot(context))])
    # Compared as the simulator compares them: a step and a sample meant
    # for the same instant may differ in their last bit (9 x 1 ms is
    # 0.009000000000000001 s, 5 x 1.8 ms 0.009 s: the logger then
    # publishes after that step).
    index = np.searchsorted(step_times, times, side="left")
    return times, states[:, index].T


def _record_logged(lift_diagram: LiftDiagram, context):
    """(sample times, every signal) of a discrete model from its loggers;
    the batched outputs from its logged state, the controller's from the
    times and the actuator states."""
    logs = {name: logger.FindLog(context)
            for name, logger in lift_diagram.loggers.items()}
    batched = {}
    if lift_diagram.state_period:
        times, states = _held_samples(lift_diagram, context,
                                      logs["model_state"])
        batched = lift_diagram.model.batch_outputs(states)
    else:
        times = next(iter(logs.values())).sample_times().copy()
        if lift_diagram.batched:
            batched = lift_diagram.model.batch_outputs(
                logs["model_state"].data().T)
    signals = {}
    for signal in lift_diagram.signals:
        if signal.name in lift_diagram.batched:
            signals[signal.name] = batched[signal.name]
        elif signal.name not in lift_diagram.controller_batched:
            signals[signal.name] = logs[signal.name].data().T.copy()
    _add_controller_batch(lift_diagram, context, times, signals)
    return times, _in_order(lift_diagram, signals)


CHECK_PERIOD = 0.05
"""Wall-clock seconds between two health checks while a run goes on."""
PROGRESS_AFTER = 2.0
"""Wall-clock seconds after which a run reports its progress."""
WATCH_AFTER = 1.0
"""Estimated wall seconds above which a continuous run is watched while
it runs (shorter ones are checked from their samples afterwards)."""
CHUNK = SENSOR_PERIOD
"""Simulated seconds a discrete plant advances between two checks (and
readings of the tilt sensor, ``lift_drake.interlocks``)."""


def _first_problem(scenario: Scenario, time, signals):
    """The first sample at which a run stops being a normal run, as a one
    line message naming the time, the quantity and the likely cause: a
    non-finite value, the lift outside its reachable range (theta in
    (0, pi/2), h in (0, L)), or a closure gap above the tolerance."""
    lift = scenario.lift
    checks = []
    for name, values in signals.items():
        bad = ~np.isfinite(values).all(axis=1)
        checks.append((bad, f"{name} is not finite",
                       "the integration diverged (an unstable time step or "
                       "scheme for this loop, or gains far beyond the "
                       "design)"))
    state = signals["lift_state"]
    theta, h = state[:, 0], state[:, 2]
    with np.errstate(invalid="ignore"):
        checks += [
            ((theta <= 0) | (h <= 0), "the platform is at or below the "
             "ground", "the lift collapsed: the controller does not hold it "
             "(gains too low?)"),
            ((theta >= math.pi / 2) | (h >= lift.top_height), "the platform "
             f"is at or above its full height N L = {lift.top_height:g} m",
             "the lift was driven past its range (gains or forces too "
             "large?)")]
        margin = signals.get("tip_margin")
        if margin is not None:
            checks.append((margin[:, 0] < 0, TIPPED, "its centre of gravity "
                           "passed over a tipping line (an edge of the "
                           "wheels' support polygon): gravity now overturns "
                           "it"))
        gaps = signals.get("constraint_violation")
        if gaps is not None:
            tolerance = scenario.closure_tolerance
            checks.append((gaps[:, 0] > tolerance, "a loop closure is open "
                           f"by more than closure_tolerance = {tolerance:g} m",
                           "the time step is too long for this loop, or the "
                           "forces too large"))
    first = None
    for bad, what, cause in checks:
        index = np.flatnonzero(bad)
        if index.size and (first is None or index[0] < first[0]):
            first = (index[0], what, cause)
    if first is None:
        return None
    k, what, cause = first
    values = ", ".join(f"{c} = {v:.6g}" for c, v in zip(
        ("theta", "h"), state[k, [0, 2]]))
    if what == TIPPED:
        values += (f", chassis tilt "
                   f"{math.degrees(signals['chassis_tilt'][k, 0]):.3g} deg")
    return _Problem(f"t = {time[k]:.4f} s: {what} ({values}): {cause}", k,
                    tipped=what == TIPPED)


TIPPED = "the machine tipped over"
"""The problem of a run on wheels whose ``tip_margin`` passed zero
(``lift_drake.chassis``): the status ``tipped``."""


class _Problem(str):
    """A problem's one-line message, the first bad sample's index, and
    whether the machine tipped."""

    def __new__(cls, message: str, index: int, tipped: bool = False):
        problem = super().__new__(cls, message)
        problem.index = index
        problem.tipped = tipped
        return problem


class StepRecorder:
    """The simulator's monitor for the implicit schemes
    (``scenario.STEP_RECORDED_SCHEMES``, whose dense output Drake 1.51
    cannot build): the state and its time derivative at every step's end,
    and from them the cubic Hermite interpolation of the steps, the one
    Drake's dense output makes of an explicit scheme's steps
    (``trajectory``). A step's end is kept before the next step's
    per-step events (the continuous plant's projection onto its closures)
    move it by at most their threshold. ``then``: a monitor called after
    (``_Watch``)."""

    def __init__(self, diagram, then=None):
        from pydrake.systems.framework import EventStatus

        self.diagram, self.then = diagram, then
        self._succeeded = EventStatus.Succeeded()
        self.times, self.states, self.rates = [], [], []

    def __call__(self, context):
        t = context.get_time()
        if self.times and t <= self.times[-1]:
            # The same instant again (the initialization's call and a
            # first step's): the latest state stands.
            del self.times[-1], self.states[-1], self.rates[-1]
        self.times.append(t)
        self.states.append(
            context.get_continuous_state_vector().CopyToVector())
        self.rates.append(self.diagram.EvalTimeDerivatives(
            context).CopyToVector())
        return self._succeeded if self.then is None else self.then(context)

    def trajectory(self):
        """The steps' cubic Hermite interpolation (a PiecewisePolynomial:
        ``vector_values`` as a dense output's)."""
        from pydrake.trajectories import PiecewisePolynomial

        if len(self.times) < 2:
            raise RuntimeError("no integration step was taken")
        return PiecewisePolynomial.CubicHermite(
            self.times, np.array(self.states).T, np.array(self.rates).T)


class _Watch:
    """The simulator's monitor: checks the run's health every CHECK_PERIOD
    of wall clock, stops it at its wall budget, reports progress."""

    def __init__(self, lift_diagram, scenario, max_wall, progress,
                 max_step_rate=None, integrator=None):
        from pydrake.systems.framework import EventStatus

        self._succeeded = EventStatus.Succeeded()     # returned every step
        self._terminate = EventStatus.ReachedTermination
        self.diagram = lift_diagram.diagram
        self.lift_diagram, self.scenario = lift_diagram, scenario
        self.max_wall, self.progress = max_wall, progress
        self.max_step_rate, self.integrator = max_step_rate, integrator
        self.start = self.last_check = self.last_report = time.perf_counter()
        self.problem = None
        self.out_of_time = False
        model = lift_diagram.model
        self._ports = [(s.name, s.port) for s in lift_diagram.signals
                       if s.port.get_system() is model]

    def __call__(self, context):
        """The simulator's monitor (continuous models): every step, the
        step budget (deterministic); the run's health at ``check``."""
        if self.max_step_rate is not None:
            t = context.get_time()
            steps = self.integrator.get_num_steps_taken()
            if steps > self.max_step_rate * max(t, 1.0):
                self.problem = (
                    f"t = {t:.4f} s: the run took {steps:,} integrator "
                    f"steps, more than its budget of {self.max_step_rate:g} "
                    "a simulated second (it rings faster than the "
                    "integrator can follow cheaply)")
                return self._terminate(self.diagram, self.problem)
        problem = self.check(context)
        if problem is not None:
            return self._terminate(self.diagram, problem)
        return self._succeeded

    def check(self, context) -> str | None:
        """The run's problem, if it has one now (at most every
        CHECK_PERIOD of wall clock); reports progress."""
        now = time.perf_counter()
        if now - self.last_check < CHECK_PERIOD:
            return None
        self.last_check = now
        t = context.get_time()
        signals = {}
        for name, port in self._ports:
            signals[name] = np.atleast_2d(port.Eval(
                port.get_system().GetMyContextFromRoot(context)))
        problem = _first_problem(self.scenario, np.array([t]), signals)
        elapsed = now - self.start
        if problem is None and self.max_wall is not None \
                and elapsed > self.max_wall:
            problem = (f"t = {t:.4f} s: the wall-clock budget --max-wall "
                       f"{self.max_wall:g} s ran out after {elapsed:.1f} s "
                       f"({t:.4g} of {self.scenario.duration:g} s simulated)")
            self.out_of_time = True
        if problem is not None:
            self.problem = problem
            return problem
        if self.progress is not None and elapsed > PROGRESS_AFTER \
                and now - self.last_report > 1.0:
            self.last_report = now
            rate = t / elapsed
            eta = (self.scenario.duration - t) / rate if rate > 0 else \
                math.inf
            self.progress(t, self.scenario.duration, elapsed, eta)
        return None


def solver_failure(context, error: BaseException) -> str:
    """One line for Drake's solver failing a step at ``context``'s time
    (a RuntimeError, or SystemExit from a failed C++ condition)."""
    lines = str(error).strip().splitlines() or [type(error).__name__]
    return (f"t = {context.get_time():.4f} s: Drake's solver failed: "
            f"{lines[0][:300]}")


def make_simulator(lift_diagram: LiftDiagram, context,
                   scenario: Scenario) -> Simulator:
    """Drake's Simulator of ``lift_diagram`` from ``context`` as
    ``simulate`` runs it: the scenario's simulator settings when there are
    continuous states (the continuous models, a discrete plant's actuator
    lag), the step bounded by ``stable_step``."""
    simulator = Simulator(lift_diagram.diagram, context)
    if context.num_continuous_states() > 0:
        ApplySimulatorConfig(scenario.simulator, simulator)
        simulator.get_mutable_integrator().set_maximum_step_size(
            min(scenario.simulator.max_step_size, stable_step(scenario)))
    return simulator


def simulate(scenario: Scenario, meshcat=None,
             lift_diagram: LiftDiagram | None = None,
             max_wall: float | None = None, progress=None,
             max_step_rate: float | None = None) -> RunResult:
    """Runs ``scenario`` from its start state for ``scenario.duration``.

    The discrete plant is logged every output period as it steps. A
    continuous model (minimal, redundant) is integrated with error control
    and its dense output (Hermite interpolation of the steps) gives the
    state at the output times, where the diagram's outputs are evaluated,
    so the output period does not cap the step size.

    ``meshcat`` draws the model live (see ``build_diagram``);
    ``lift_diagram`` reuses a diagram already built: ``scenario`` may then
    differ from the one it was built for in ``Scenario.CONTEXT_FIELDS``
    (load mass, gains, T_a, heights, run settings), which are set in the
    context.

    A run that stops being a normal run raises ``RunError`` (with the time
    histories up to there as ``partial``): a non-finite state, the lift out
    of its reachable range, a closure open beyond
    ``scenario.closure_tolerance``, Drake's solver failing, or more than
    ``max_wall`` seconds of wall clock, or (a continuous model) more
    integrator steps than ``max_step_rate`` a simulated second (counted
    from the start, from the first second on): a budget that, unlike the
    wall clock's, stops the same run at the same step on any machine (the
    tuner cuts a candidate that rings short with it). ``progress(t,
    duration, elapsed, eta)`` is called about once a second once a run has
    taken PROGRESS_AFTER seconds.
    """
    if max_step_rate is not None:
        check_positive("max_step_rate", max_step_rate)
    with single_blas_thread():
        start = time.perf_counter()
        built_here = lift_diagram is None
        lift_diagram = lift_diagram or build_diagram(scenario, meshcat)
        build_time = time.perf_counter() - start if built_here else 0.0
        context = lift_diagram.create_context(scenario)
        simulator = make_simulator(lift_diagram, context, scenario)
        continuous = not lift_diagram.is_discrete
        integrator = simulator.get_mutable_integrator()
        watch = _Watch(lift_diagram, scenario, max_wall, progress,
                       max_step_rate, integrator)
        events = []          # RunResult.events, in the order they happen
        interlocks = Interlocks(lift_diagram, scenario, events)
        # A monitor costs a Python call (6 us) per step: the continuous
        # models get one when someone watches (progress, a wall budget) or
        # the run may be long, not in a sweep's short cases; the discrete
        # plant, whose steps are fixed, is advanced in chunks checked in
        # between (the same steps either way).
        watched = continuous and (
            max_wall is not None or progress is not None
            or max_step_rate is not None
            or estimate_wall_time(scenario) > WATCH_AFTER)
        recorder = (StepRecorder(lift_diagram.diagram,
                                 watch if watched else None)
                    if continuous and scenario.simulator.integration_scheme
                    in STEP_RECORDED_SCHEMES else None)
        if recorder is not None:
            simulator.set_monitor(recorder)
        elif watched:
            simulator.set_monitor(watch)
        failure = None
        start = time.perf_counter()
        try:
            simulator.Initialize()
            if interlocks.active:
                interlocks.at_start(context)
            if continuous:
                if recorder is None:
                    integrator.StartDenseIntegration()
                simulator.AdvanceTo(scenario.duration)
            else:
                chunk = max(CHUNK, scenario.plant.time_step)
                timed = [e for e in lift_diagram.model.timed_events(
                    scenario) if e[0] <= scenario.duration]
                while context.get_time() < scenario.duration and \
                        watch.check(context) is None:
                    target = min(scenario.duration,
                                 context.get_time() + chunk)
                    if timed and timed[0][0] <= target:
                        target = timed[0][0]
                    simulator.AdvanceTo(target)
                    while timed and timed[0][0] <= context.get_time():
                        when, what, action = timed.pop(0)
                        action(context)
                        events.append(f"t = {when:g} s: {what}")
                    interlocks.check(context)
        except (RuntimeError, SystemExit) as e:
            # Drake's solvers report a failed step as RuntimeError, and a
            # failed C++ condition as SystemExit: both end this run.
            failure = solver_failure(context, e)
        wall_time = time.perf_counter() - start
        start = time.perf_counter()
        reached = context.get_time()
        try:
            if continuous:
                trajectory = (integrator.StopDenseIntegration()
                              if recorder is None else recorder.trajectory())
                times = output_times(scenario)
                times = times[times <= reached + 1e-12]
                signals = _record_dense(lift_diagram, context, trajectory,
                                        times)
            else:
                times, signals = _record_logged(lift_diagram, context)
        except (RuntimeError, SystemExit):
            if failure is None and watch.problem is None:
                raise
            times, signals = None, None       # nothing usable to keep
        record_time = time.perf_counter() - start
    statistics = lift_diagram.model.run_statistics(context)
    if continuous:
        statistics.update(
            derivative_evaluations=integrator.get_num_derivative_evaluations(),
            steps=integrator.get_num_steps_taken())
    result = None if times is None else RunResult(
        scenario=scenario, time=times, signals=signals,
        signal_columns={s.name: s.columns for s in lift_diagram.signals},
        wall_time=wall_time, record_time=record_time, build_time=build_time,
        events=events, statistics=statistics)
    problem = (None if result is None else
               _first_problem(scenario, result.time, result.signals))
    if problem is not None:
        # The histories up to the first bad sample, not what came after.
        end = problem.index + 1
        result.time = result.time[:end]
        result.signals = {name: values[:end]
                          for name, values in result.signals.items()}
    problem = problem or watch.problem or failure
    if problem is not None:
        error = OutOfTime if (watch.out_of_time and problem is
                              watch.problem) else \
            Tipped if getattr(problem, "tipped", False) else RunError
        raise error(f"scenario {scenario.name!r}, model "
                    f"{scenario.model!r}: {problem}", partial=result)
    return result


_RESULT_FIELDS = ("time", "signals", "signal_columns", "wall_time",
                  "record_time", "build_time", "events", "statistics")
_DIAGRAMS: list = []
"""The diagrams this process has built for simulate_many, reused for every
scenario that differs from theirs only in Scenario.CONTEXT_FIELDS."""
_MAX_DIAGRAMS = 8


def _reusing_simulate(scenario: Scenario) -> RunResult:
    """simulate() on a diagram this process built before for the same
    structure (the case's parameters set in the context), else a new one."""
    for built in _DIAGRAMS:
        if built.structural_difference(scenario) is None:
            return simulate(scenario, lift_diagram=built)
    result_start = time.perf_counter()
    built = build_diagram(scenario)
    build_time = time.perf_counter() - result_start
    _DIAGRAMS.insert(0, built)
    del _DIAGRAMS[_MAX_DIAGRAMS:]
    result = simulate(scenario, lift_diagram=built)
    result.build_time = build_time
    return result


def _simulate_from_yaml(text: str) -> dict:
    """Worker of simulate_many: a scenario as YAML in, arrays out (plain
    data crosses the process boundary)."""
    from pydrake.common.yaml import yaml_load_typed

    try:
        result = _reusing_simulate(yaml_load_typed(schema=Scenario,
                                                   data=text))
    except RunError as e:
        # Its partial result holds the scenario, whose Drake configs do
        # not pickle: the message crosses the process boundary alone.
        raise RunError(str(e)) from None
    return {name: getattr(result, name) for name in _RESULT_FIELDS}


PARENT_POLL = 0.2
"""Seconds between a worker's checks that the process that started it is
still there."""


PR_SET_PDEATHSIG = 1
"""Linux's prctl option: a signal the kernel sends this process when the
thread that started it ends (prctl(2))."""


def _watch_parent(parent: int) -> None:
    """Worker initializer: end this worker as soon as its parent is gone,
    however the parent died (SIGKILL included), so no worker outlives it.
    On Linux the kernel kills it (``PR_SET_PDEATHSIG``; the pools are
    started and used by one thread); everywhere a thread also polls the
    parent's id, the only check elsewhere. That thread needs the
    interpreter's lock, which a long call into Drake may hold (a chunk of
    simulation with no Python system in the diagram): under a CPU load,
    with the thread alone, a worker outlived its killed parent by more
    than 5 s. Ctrl-C, which the
    terminal sends to the whole process group, is the parent's to handle
    (it stops the workers): ignored here, so no worker prints a traceback
    of its own."""
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:             # gone before the line above
        os._exit(1)

    def watch():
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(PARENT_POLL)

    threading.Thread(target=watch, name="watch-parent", daemon=True).start()


def _stop_pool(pool) -> None:
    """Ends a pool at once: pending runs cancelled, running workers
    terminated (an interrupt, a SIGTERM or a failed run ends the batch)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=5)
    # The pool's manager thread notices its dead workers and closes its
    # wake-up pipe; left running, it races concurrent.futures' exit hook,
    # which checks the pipe's flag and then writes to it: "OSError: Bad
    # file descriptor" printed at the interpreter's exit after a SIGTERM
    # (seen once in CI). Joined, the thread has closed and flagged it.
    manager = getattr(pool, "_executor_manager_thread", None)
    if manager is not None:
        manager.join(timeout=5)


def _expected_cost(scenario: Scenario) -> float:
    """Rough wall seconds of a run, for scheduling only."""
    return (MODELS.get(scenario.model).expected_cost * scenario.duration
            * DRIVES.get(scenario.drive.type).cost_factor)


def default_jobs() -> int:
    """Worker processes for simulate_many: one per core."""
    return max(1, os.cpu_count() or 1)


def simulate_many(scenarios, jobs: int | None = None, on_done=None):
    """Simulates ``scenarios`` (a list) with ``jobs`` worker processes
    (None: one per core; 1: in this process) and returns their RunResults
    in the same order. ``on_done(index, result)`` is called as each one
    finishes. Each process builds a diagram once per structure and runs
    every scenario of that structure on it, changing only the context."""
    from pydrake.common.yaml import yaml_dump_typed

    scenarios = [s.validate() for s in scenarios]
    jobs = default_jobs() if jobs is None else jobs
    if jobs < 1:
        raise UserError(f"jobs = {jobs!r} is invalid: must be >= 1")
    results = [None] * len(scenarios)
    if jobs == 1 or len(scenarios) == 1:
        for k, scenario in enumerate(scenarios):
            results[k] = _reusing_simulate(scenario)
            if on_done:
                on_done(k, results[k])
        return results
    context = multiprocessing.get_context("spawn")
    # Longest first, so that no long run starts last.
    order = sorted(range(len(scenarios)),
                   key=lambda k: -_expected_cost(scenarios[k]))
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=context,
                               initializer=_watch_parent,
                               initargs=(os.getpid(),))
    try:
        futures = {pool.submit(_simulate_from_yaml,
                               yaml_dump_typed(scenarios[k])): k
                   for k in order}
        for future in as_completed(futures):
            k = futures[future]
            results[k] = RunResult(scenario=scenarios[k], **future.result())
            if on_done:
                on_done(k, results[k])
    except BaseException:
        _stop_pool(pool)
        raise
    pool.shutdown()
    return results
