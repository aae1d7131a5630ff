"""Running a scenario and holding what it produced.

``simulate(scenario)`` builds the closed loop, runs it for T_s and returns a
``RunResult``: the time histories at every output sample, the wall time of
the simulation (the paper's "computational time") and, for the plant, the
constraint violation and platform tilt. ``simulate_many`` runs a list of
scenarios on several processes.
"""

import io
import math
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from lift_drake.design import feedback_gains, linearize_at
from lift_drake.diagram import LiftDiagram, build_diagram
from lift_drake.io import write_text_atomic
from lift_drake.minimal_model import LIFT_STATE_NAMES
from lift_drake.scenario import Scenario

FORCE_NAMES = ("feedforward_force", "feedback_force", "control_force")
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")
PLANT_COLUMNS = ["constraint_violation", "platform_tilt"]


@dataclass
class RunResult:
    """Time histories of one run, sampled every ``output_period``."""

    scenario: Scenario
    time: np.ndarray
    lift_state: np.ndarray
    """(N, 6): theta, theta', h, h', s, s' (LIFT_STATE_NAMES)."""
    forces: np.ndarray
    """(N, 3): F_FF, F_FB, F_c (N), FORCE_NAMES."""
    wall_time: float
    """Wall-clock seconds of the simulation (see ``simulate``)."""
    constraint_violation: np.ndarray | None = None
    """(N,): the largest ball-constraint violation (m); plant only."""
    platform_tilt: np.ndarray | None = None
    """(N,): the platform's largest of |roll|, |pitch| (rad); plant only."""

    def __getitem__(self, name: str) -> np.ndarray:
        """A column by name: 't', a LIFT_STATE_NAMES or FORCE_NAMES entry,
        or (plant only) a PLANT_COLUMNS entry."""
        if name == "t":
            return self.time
        if name in LIFT_STATE_NAMES:
            return self.lift_state[:, LIFT_STATE_NAMES.index(name)]
        if name in FORCE_NAMES:
            return self.forces[:, FORCE_NAMES.index(name)]
        if name in PLANT_COLUMNS and getattr(self, name) is not None:
            return getattr(self, name)
        raise KeyError(f"no column {name!r} in this run")

    @property
    def columns(self) -> list[str]:
        names = ["t", *LIFT_STATE_NAMES, *FORCE_NAMES]
        if self.constraint_violation is not None:
            names += PLANT_COLUMNS
        return names

    def to_csv_text(self) -> str:
        table = np.column_stack([self[name] for name in self.columns])
        buffer = io.StringIO()
        np.savetxt(buffer, table, delimiter=",", fmt="%.12g",
                   header=",".join(self.columns), comments="")
        return buffer.getvalue()

    def write_csv(self, filename) -> None:
        """Writes the time histories as CSV (atomically)."""
        write_text_atomic(filename, self.to_csv_text())


def _plant_columns(lift_diagram: LiftDiagram, states: np.ndarray):
    """(lift state, constraint violation, platform tilt) at every logged
    plant state (columns of ``states``)."""
    lift = lift_diagram.lift_plant
    plant_context = lift.plant.CreateDefaultContext()
    n = states.shape[1]
    lift_states, violations, tilts = np.empty((n, 6)), np.empty(n), \
        np.empty(n)
    for k in range(n):
        lift.plant.SetPositionsAndVelocities(plant_context, states[:, k])
        lift_states[k], violations[k], tilts[k] = lift.measure(plant_context)
    return lift_states, violations, tilts


def _sample_dense_output(lift_diagram: LiftDiagram, trajectory,
                         times: np.ndarray):
    """(lift_state, forces) of a continuous model at ``times`` from the
    integrator's dense output of the model's state."""
    states = trajectory.vector_values(times).T
    lift_state = lift_diagram.lift_states_from_states(states)
    controller = lift_diagram.controller
    s, s_dot = lift_state[:, 4], lift_state[:, 5]
    feedforward = controller.feedforward.force(times)
    feedback = controller.feedback.force(s, s_dot)
    return lift_state, np.column_stack([feedforward, feedback,
                                        feedforward + feedback])


STABILITY_FRACTION = 0.85
"""Fraction of an explicit Runge-Kutta method's stability limit that
``stable_step`` allows."""
STABILITY_INTERVALS = {"runge_kutta2": 2.0, "runge_kutta3": 2.5,
                       "runge_kutta5": 3.3, "bogacki_shampine3": 2.5}
"""Length of the real stability interval of Drake's explicit schemes."""


def stable_step(scenario: Scenario) -> float:
    """The largest step an explicit integrator can take stably on the
    closed loop: ``STABILITY_FRACTION`` of its stability interval over the
    fastest pole of the loop linearized at theta_e (eqs. 68-71). Error
    control alone would find this limit too, by rejecting the steps that
    cross it; capping the step there avoids those rejections (a fifth of
    the derivative evaluations of case B1 on the redundant model). Implicit
    schemes and unknown ones: no cap (inf)."""
    interval = STABILITY_INTERVALS.get(scenario.simulator.integration_scheme)
    if interval is None:
        return math.inf
    lift = scenario.lift
    k_c, sigma_c = (0.0, 0.0) if scenario.controller == "equilibrium_force" \
        else feedback_gains(lift)
    poles = linearize_at(lift, lift.theta_e, k_c, sigma_c).poles
    return STABILITY_FRACTION * interval / np.max(np.abs(poles))


def output_times(scenario: Scenario) -> np.ndarray:
    """0, Delta t, 2 Delta t, ... up to T_s (Table 7)."""
    n = int(np.floor(scenario.duration / scenario.output_period + 1e-9))
    return np.arange(n + 1) * scenario.output_period


def simulate(scenario: Scenario, meshcat=None,
             lift_diagram: LiftDiagram | None = None) -> RunResult:
    """Runs ``scenario`` from its start state for ``scenario.duration``.

    The discrete plant is logged every output period as it steps
    (``wall_time`` covers the stepping; the lift state, constraint
    violation and tilt are computed from the logged states afterwards). A
    continuous model (minimal, redundant) is integrated with error control
    and its dense output (Hermite interpolation of the steps) is sampled at
    the output times, so the output period does not cap the step size.
    ``wall_time`` covers the integration and the sampling.

    ``meshcat`` draws the plant live (see ``build_diagram``);
    ``lift_diagram`` reuses a diagram already built for this scenario.
    """
    lift_diagram = lift_diagram or build_diagram(scenario, meshcat)
    context = lift_diagram.create_context()
    simulator = Simulator(lift_diagram.diagram, context)
    continuous = lift_diagram.lift_plant is None
    if continuous:
        ApplySimulatorConfig(scenario.simulator, simulator)
        integrator = simulator.get_mutable_integrator()
        integrator.set_maximum_step_size(
            min(scenario.simulator.max_step_size, stable_step(scenario)))
    simulator.Initialize()
    start = time.perf_counter()
    if continuous:
        integrator.StartDenseIntegration()
        simulator.AdvanceTo(scenario.duration)
        trajectory = integrator.StopDenseIntegration()
        times = output_times(scenario)
        # The model holds the diagram's only continuous state.
        lift_state, forces = _sample_dense_output(lift_diagram, trajectory,
                                                  times)
        wall_time = time.perf_counter() - start
        return RunResult(scenario=scenario, time=times,
                         lift_state=lift_state, forces=forces,
                         wall_time=wall_time)

    simulator.AdvanceTo(scenario.duration)
    wall_time = time.perf_counter() - start
    logs = {name: logger.FindLog(context)
            for name, logger in lift_diagram.loggers.items()}
    forces = np.column_stack([logs[name].data()[0] for name in FORCE_NAMES])
    lift_state, violation, tilt = _plant_columns(
        lift_diagram, logs["plant_state"].data())
    return RunResult(scenario=scenario,
                     time=logs["plant_state"].sample_times().copy(),
                     lift_state=lift_state, forces=forces,
                     wall_time=wall_time, constraint_violation=violation,
                     platform_tilt=tilt)


def _simulate_from_yaml(text: str) -> dict:
    """Worker of simulate_many: a scenario as YAML in, arrays out (plain
    data crosses the process boundary)."""
    from pydrake.common.yaml import yaml_load_typed

    result = simulate(yaml_load_typed(schema=Scenario, data=text))
    return {name: getattr(result, name) for name in (
        "time", "lift_state", "forces", "wall_time",
        "constraint_violation", "platform_tilt")}


def _expected_cost(scenario: Scenario) -> float:
    """Rough wall seconds per simulated second, for scheduling only."""
    per_second = {"minimal": 0.01, "plant": 0.15, "redundant": 0.6}
    return per_second[scenario.model] * scenario.duration


def default_jobs() -> int:
    """Worker processes for simulate_many: one per core."""
    return max(1, os.cpu_count() or 1)


def simulate_many(scenarios, jobs: int | None = None, on_done=None):
    """Simulates ``scenarios`` (a list) with ``jobs`` worker processes
    (None: one per core; 1: in this process) and returns their RunResults
    in the same order. ``on_done(index, result)`` is called as each one
    finishes."""
    from pydrake.common.yaml import yaml_dump_typed

    scenarios = [s.validate() for s in scenarios]
    jobs = default_jobs() if jobs is None else jobs
    if jobs < 1:
        raise ValueError(f"jobs = {jobs!r} is invalid: must be >= 1")
    results = [None] * len(scenarios)
    if jobs == 1 or len(scenarios) == 1:
        for k, scenario in enumerate(scenarios):
            results[k] = simulate(scenario)
            if on_done:
                on_done(k, results[k])
        return results
    context = multiprocessing.get_context("spawn")
    # One BLAS thread per worker: the workers already fill the cores, and
    # the redundant model's small solves only lose from threading.
    saved = {v: os.environ.get(v) for v in BLAS_THREAD_VARIABLES}
    os.environ.update({v: "1" for v in BLAS_THREAD_VARIABLES})
    # Longest first, so that no long run starts last.
    order = sorted(range(len(scenarios)),
                   key=lambda k: -_expected_cost(scenarios[k]))
    try:
        with ProcessPoolExecutor(max_workers=jobs,
                                 mp_context=context) as pool:
            futures = {pool.submit(_simulate_from_yaml,
                                   yaml_dump_typed(scenarios[k])): k
                       for k in order}
            for future in as_completed(futures):
                k = futures[future]
                results[k] = RunResult(scenario=scenarios[k],
                                       **future.result())
                if on_done:
                    on_done(k, results[k])
    finally:
        for variable, value in saved.items():
            if value is None:
                os.environ.pop(variable, None)
            else:
                os.environ[variable] = value
    return results
