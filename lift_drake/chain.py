"""Simulate any linkage's closed chain from its SDF.

``simulate_chain(sdf_text, config)`` integrates the SDF's mechanism in
continuous time with its ``drake:ball_constraint`` closures exact
(``lift_drake.models.continuous_plant.ClosedChain``: the accelerations from
the constrained equations of motion, the state projected back onto the
closures after every step, the partition of the closure Jacobian re-chosen
where it degenerates, a rank-revealing solve where the Jacobian itself
loses rank) and returns the time histories: joint positions and speeds,
the mechanical energy, the closure gaps and any points the caller names.
Nothing of the lift is involved: a lift table's four-bar, a boom or the
IFToMM benchmark problems (``lift_drake.linkages``) run the same way, and
``lift-drake chain SDF`` writes the histories as CSV.

The initial state: the SDF's configuration, with the joint positions the
caller gives (``positions``) and the others solved so that every closure
holds (Newton, least squares, the given joints kept); the joint speeds the
caller gives (``velocities``) and the others solved from the closures'
velocity equations the same way. An initial state that cannot close is a
one-line error naming the joints.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import (ApplySimulatorConfig, Simulator,
                                      SimulatorConfig)
from pydrake.systems.framework import DiagramBuilder

from lift_drake.errors import UserError
from lift_drake.models.continuous_plant import (ClosedChain,
                                                ClosedChainSystem)
from lift_drake.parameters import check_nonnegative, check_positive

MAX_CHAIN_SAMPLES = 1_000_000
"""The most samples a chain run records."""


def _default_simulator() -> SimulatorConfig:
    """Fifth order with error control at relative accuracy 1e-8 and steps
    of at most 0.05 s: the IFToMM problems' high-precision bound (1e-3 m on
    A02's B0 over 20 s) is met from accuracy 1e-6 on (4e-4 m there)."""
    return SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-8,
                           max_step_size=0.05)


@dataclass
class ChainConfig:
    """What ``simulate_chain`` needs besides the SDF."""

    duration: float = 1.0
    """Simulated time (s)."""
    sample_period: float = 0.01
    """Time (s) between recorded samples (the integrator's steps end on
    them)."""
    gravity: float = 9.81
    """Gravity (m/s^2) along -z."""
    positions: dict[str, float] = field(default_factory=dict)
    """Initial positions (rad or m) of named joints, from the SDF's
    configuration; the others are solved so that the closures hold."""
    velocities: dict[str, float] = field(default_factory=dict)
    """Initial speeds (rad/s or m/s) of named joints; the others are
    solved from the closures' velocity equations (unnamed joints that
    remain free start at rest)."""
    points: dict[str, tuple[str, tuple[float, float, float]]] = field(
        default_factory=dict)
    """Points to record, by label: (body name, position in the body's
    frame, m); their world positions and velocities are recorded."""
    simulator: SimulatorConfig = field(default_factory=_default_simulator)
    """Drake's integrator settings (scheme, accuracy, largest step)."""
    singular_passages: bool = True
    """Watch for singular configurations and pass them (``ClosedChain.
    derivatives``); False solves the partition's KKT system everywhere
    (faster where the mechanism never comes near one)."""


@dataclass
class ChainRun:
    """The time histories of a ``simulate_chain`` run."""

    times: np.ndarray
    positions: np.ndarray
    """(samples, n_q) joint positions, columns ``position_names``."""
    velocities: np.ndarray
    """(samples, n_v) joint speeds, columns ``velocity_names``."""
    position_names: list
    velocity_names: list
    energy: np.ndarray
    """Kinetic plus gravitational potential energy (J) of every sample."""
    kinetic_energy: np.ndarray
    """Kinetic energy (J) of every sample."""
    closure_gap: np.ndarray
    """The largest closure gap (m) of every sample."""
    points: dict
    """label -> (samples, 6): world position and velocity of each point."""
    statistics: dict
    """The run's closure statistics (``ClosedChainSystem``), its steps and
    derivative evaluations, the partitions it used and the steps solved
    with the rank-revealing solve."""

    @property
    def energy_drift(self) -> float:
        """max |E - E_0| / max(|E_0|, the largest kinetic energy): the
        relative drift of the mechanical energy (J/J; its zero is the
        potential's, z = 0, hence the kinetic energy in the scale)."""
        from_start = np.abs(self.energy - self.energy[0]).max()
        scale = max(abs(self.energy[0]), self.kinetic_energy.max())
        return float(from_start / scale) if scale > 0 else 0.0

    def csv_text(self) -> str:
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        point_columns = [f"{label}.{c}" for label in self.points
                         for c in ("x", "y", "z", "vx", "vy", "vz")]
        writer.writerow(["t"] + [f"q.{n}" for n in self.position_names]
                        + [f"v.{n}" for n in self.velocity_names]
                        + point_columns
                        + ["energy", "kinetic_energy", "closure_gap"])
        for k, t in enumerate(self.times):
            row = [t, *self.positions[k], *self.velocities[k]]
            for values in self.points.values():
                row.extend(values[k])
            row.extend([self.energy[k], self.kinetic_energy[k],
                        self.closure_gap[k]])
            writer.writerow([f"{x:.17g}" for x in row])
        return out.getvalue()

    def summary(self) -> dict:
        return {"samples": len(self.times),
                "duration": float(self.times[-1]),
                "energy_drift": self.energy_drift,
                "max_sample_closure_gap": float(self.closure_gap.max()),
                **self.statistics}


def _joint_indices(plant, names: dict, kind: str) -> dict:
    """{joint name: index of its one position or velocity} for the
    joints named in ``names``: one-line errors for unknown joints and
    joints with more than one coordinate."""
    known = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_positions() == 1:
            known[joint.name()] = (joint.position_start() if kind == "position"
                                   else joint.velocity_start())
    found = {}
    for name, value in names.items():
        if name not in known:
            choices = ", ".join(sorted(known)) or "none"
            raise UserError(f"{kind} of joint {name!r}: the SDF has no such "
                            f"one-coordinate joint (its joints: {choices})")
        if not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise UserError(f"{kind} of joint {name!r} = {value!r} is "
                            "invalid: must be a finite number")
        found[name] = known[name]
    return found


def initial_state(chain: ClosedChain, positions: dict, velocities: dict):
    """x = [q; v] on the closures with the given joints' positions and
    speeds (see the module docstring)."""
    plant = chain.plant
    q = np.array(chain.sdf_positions, float)
    fixed_q = _joint_indices(plant, positions, "position")
    for name, i in fixed_q.items():
        q[i] = positions[name]
    q = chain.close(q, keep=list(fixed_q.values()), names=list(fixed_q))
    fixed_v = _joint_indices(plant, velocities, "velocity")
    v = np.zeros(chain.n_v)
    keep = list(fixed_v.values())
    v[keep] = [velocities[name] for name in fixed_v]
    J = chain.jacobian(q)
    free = np.setdiff1d(np.arange(chain.n_v), keep)
    if len(free) and len(J):
        solution = np.linalg.lstsq(J[:, free], -J[:, keep] @ v[keep],
                                   rcond=None)[0]
        v[free] = solution
    residual = float(np.abs(J @ v).max()) if len(J) else 0.0
    scale = max(1.0, float(np.abs(v).max()))
    if residual > 1e-9 * scale:
        raise UserError(
            f"the initial speeds of {', '.join(fixed_v) or 'no joint'} are "
            f"not compatible with the closures: they open at "
            f"{residual:.3g} m/s (they fix more of the motion than the "
            "mechanism's mobility allows, or contradict it)")
    return np.concatenate([q, v])


def simulate_chain(sdf_text: str, config: ChainConfig | None = None,
                   applied_force=None) -> ChainRun:
    """Integrates the closed chain of ``sdf_text`` (see the module
    docstring). ``applied_force``: a function (plant, context, v, scalar
    type) -> generalized forces added to the plant's (``ClosedChain.
    applied_force``; ``linkages.andrews_forces`` is one)."""
    from lift_drake.scenario import check_simulator_config

    config = config or ChainConfig()
    check_positive("duration", config.duration)
    check_positive("sample_period", config.sample_period)
    check_nonnegative("gravity", config.gravity)
    check_simulator_config(config.simulator)
    samples = int(round(config.duration / config.sample_period)) + 1
    if samples > MAX_CHAIN_SAMPLES:
        raise UserError(
            f"duration / sample_period = {samples - 1} samples: at most "
            f"{MAX_CHAIN_SAMPLES - 1} (raise sample_period)")
    chain = ClosedChain(sdf_text, gravity=config.gravity,
                        singular_passages=config.singular_passages)
    chain.applied_force = applied_force
    plant = chain.plant
    tracked = {}
    for label, (body_name, point) in config.points.items():
        try:
            body = plant.GetBodyByName(body_name)
        except RuntimeError:
            raise UserError(f"point {label!r}: the SDF has no body "
                            f"{body_name!r}") from None
        tracked[label] = (body, np.asarray(point, float).reshape(3, 1))
    x0 = initial_state(chain, config.positions, config.velocities)

    builder = DiagramBuilder()
    system = builder.AddSystem(ClosedChainSystem(chain))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    own = system.GetMyMutableContextFromRoot(context)
    system.get_input_port().FixValue(own, np.zeros(
        system.get_input_port().size()))
    own.SetContinuousState(x0)
    simulator = Simulator(diagram, context)
    ApplySimulatorConfig(config.simulator, simulator)
    simulator.Initialize()

    plant_context = plant.CreateDefaultContext()
    world = plant.world_frame()
    times = np.linspace(0.0, (samples - 1) * config.sample_period, samples)
    states = np.empty((samples, chain.n_q + chain.n_v))
    energy, kinetic, gaps = (np.empty(samples) for _ in range(3))
    point_values = {label: np.empty((samples, 6)) for label in tracked}
    for k, t in enumerate(times):
        if k:
            simulator.AdvanceTo(t)
        x = own.get_continuous_state_vector().CopyToVector()
        states[k] = x
        plant.SetPositionsAndVelocities(plant_context, x)
        kinetic[k] = plant.CalcKineticEnergy(plant_context)
        energy[k] = kinetic[k] + plant.CalcPotentialEnergy(plant_context)
        gaps[k] = (chain.closure_distances(x[:chain.n_q]).max()
                   if chain.specs else 0.0)
        for label, (body, point) in tracked.items():
            frame = body.body_frame()
            p = plant.CalcPointsPositions(plant_context, frame, point,
                                          world)[:, 0]
            Jv = plant.CalcJacobianTranslationalVelocity(
                plant_context, JacobianWrtVariable.kV, frame, point, world,
                world)
            point_values[label][k] = np.concatenate(
                [p, Jv @ x[chain.n_q:]])
    integrator = simulator.get_integrator()
    statistics = {**system.ClosureStatistics(own),
                  **chain.solve_statistics(),
                  "steps": integrator.get_num_steps_taken(),
                  "derivative_evaluations":
                      integrator.get_num_derivative_evaluations()}
    return ChainRun(times=times, positions=states[:, :chain.n_q],
                    velocities=states[:, chain.n_q:],
                    position_names=list(plant.GetPositionNames(
                        add_model_instance_prefix=False)),
                    velocity_names=list(plant.GetVelocityNames(
                        add_model_instance_prefix=False)),
                    energy=energy, kinetic_energy=kinetic,
                    closure_gap=gaps, points=point_values,
                    statistics=statistics)


def write_chain(folder, run: ChainRun, name: str = "chain") -> list:
    """NAME.csv (the histories) and NAME_summary.json, published together
    into the output folder ``folder``."""
    from lift_drake.outputs import publish

    with publish(folder, "chain") as staging:
        staging.write_text(f"{name}.csv", run.csv_text())
        staging.write_text(f"{name}_summary.json", json.dumps(
            run.summary(), indent=2) + "\n")
    return staging.published()

