"""Running a scenario and holding what it produced.

``simulate(scenario)`` builds the closed loop, runs it for T_s and returns a
``RunResult``: the logged time histories, the wall time of the simulation
(the paper's "computational time") and, for the plant, the constraint
violation at every output sample.
"""

import io
import time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from lift_drake.diagram import LiftDiagram, build_diagram
from lift_drake.io import write_text_atomic
from lift_drake.minimal_model import LIFT_STATE_NAMES
from lift_drake.scenario import Scenario

FORCE_NAMES = ("feedforward_force", "feedback_force", "control_force")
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
    """Wall-clock seconds spent in Simulator.AdvanceTo."""
    constraint_violation: np.ndarray | None = None
    """(N,): the largest ball-constraint violation (m); plant only."""
    platform_tilt: np.ndarray | None = None
    """(N,): the platform's largest of |roll|, |pitch| (rad); plant only."""

    def __getitem__(self, name: str) -> np.ndarray:
        """A column by name: 't', a LIFT_STATE_NAMES or FORCE_NAMES entry,
        or 'constraint_violation'."""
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


def _plant_columns(lift_diagram: LiftDiagram, context):
    """(constraint violation, platform tilt) at every logged plant state."""
    lift = lift_diagram.lift_plant
    states = lift_diagram.loggers["plant_state"].FindLog(context).data()
    plant_context = lift.plant.CreateDefaultContext()
    violations = np.empty(states.shape[1])
    tilts = np.empty(states.shape[1])
    for k in range(states.shape[1]):
        lift.plant.SetPositionsAndVelocities(plant_context, states[:, k])
        violations[k] = lift.constraint_violations(plant_context).max()
        tilts[k] = np.abs(lift.platform_tilt(plant_context)).max()
    return violations, tilts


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


def output_times(scenario: Scenario) -> np.ndarray:
    """0, Delta t, 2 Delta t, ... up to T_s (Table 7)."""
    n = int(np.floor(scenario.duration / scenario.output_period + 1e-9))
    return np.arange(n + 1) * scenario.output_period


def simulate(scenario: Scenario, meshcat=None,
             lift_diagram: LiftDiagram | None = None) -> RunResult:
    """Runs ``scenario`` from its start state for ``scenario.duration``.

    The discrete plant is logged every output period as it steps. A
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
    simulator.Initialize()
    start = time.perf_counter()
    if continuous:
        integrator = simulator.get_mutable_integrator()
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
    lift_log = logs["lift_state"]
    forces = np.column_stack([logs[name].data()[0] for name in FORCE_NAMES])
    violation, tilt = _plant_columns(lift_diagram, context)
    return RunResult(scenario=scenario, time=lift_log.sample_times().copy(),
                     lift_state=lift_log.data().T.copy(), forces=forces,
                     wall_time=wall_time, constraint_violation=violation,
                     platform_tilt=tilt)
