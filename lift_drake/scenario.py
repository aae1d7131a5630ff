"""Scenarios: what one closed-loop run of the lift is made of.

A ``Scenario`` names the model, the lift and controller parameters, the
simulated time and output period (Table 7), and Drake's own configuration
structs for the plant, the simulator and the visualization. It loads from
YAML with ``pydrake.common.yaml``; the paper's cases A1-A3 and B1-B3
(Table 10) and the agreement tests of Section 6.4 ship as named scenarios in
``scenarios/``.
"""

import copy
import dataclasses
import typing
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig
from pydrake.visualization import VisualizationConfig

from lift_drake.controllers import CONTROLLERS
from lift_drake.errors import UserError
from lift_drake.io import ConfigError, load_yaml_typed
from lift_drake.models import MODELS, check_mechanism_file
from lift_drake.parameters import LiftParameterError, LiftParameters, \
    check_height, check_positive
from lift_drake.paths import SCENARIO_DIR


def _default_simulator_config() -> SimulatorConfig:
    """Table 7 for the continuous models: relative accuracy 1e-8 (Drake's
    error control has one accuracy; Table 7's absolute 1e-10 has no
    counterpart). Fifth order: the output is sampled from the dense output,
    so the steps are free to grow where the motion is slow."""
    return SimulatorConfig(integration_scheme="runge_kutta5",
                           accuracy=1e-8, max_step_size=0.05)


def _default_plant_config() -> MultibodyPlantConfig:
    from lift_drake.models.plant import default_plant_config

    return default_plant_config()


@dataclass
class Scenario:
    """One closed-loop run (defaults: Table 7 and the reference parameters
    of cases A1 and B1)."""

    name: str = "custom"
    """A short label, used for file names and tables."""
    description: str = ""
    model: str = "minimal"
    """A registered model (``lift_drake.models.MODELS``): minimal, plant,
    redundant."""
    controller: str = "feedforward_feedback"
    """A registered controller (``lift_drake.controllers.CONTROLLERS``):
    feedforward_feedback (the paper's F_FF + F_FB, eq. 60) or
    equilibrium_force (switched off at F_e, the static test of Section
    6.4)."""
    controller_blocks: str = "leaf_systems"
    """How the controller is built: 'leaf_systems' (the Python LeafSystems
    SmoothstepFeedforward and PdFeedback) or 'primitives' (the same laws
    from Drake's C++ TrajectorySource and AffineSystem; faster)."""
    redundant_method: str = "augmented"
    """For the redundant model, how q'' is solved: 'augmented' (eq. 164 as
    it stands) or 'partitioned' (the same equations in the GCP partition,
    faster; see RedundantFormulation.accelerations)."""
    lift: LiftParameters = field(default_factory=LiftParameters)
    """Tables 1-3; ``lift.control`` holds T_a and the gains (Table 10)."""
    mechanism: typing.Optional[str] = None
    """A mechanism YAML file (``lift_drake.mechanism``; relative paths from
    the scenario's folder) for the models that read mechanism data (the
    redundant model), instead of the paper's lift built from ``lift``; a
    run of it starts from the configuration the file poses. None: the
    lift of ``lift``."""
    initial_height: typing.Optional[float] = None
    """Platform height at t = 0, at rest (m); None: lift.physical.
    initial_height (h_0), or h_e for the equilibrium_force controller."""
    duration: float = 10.0
    """T_s (s), Table 7."""
    output_period: float = 1e-3
    """Delta t of the logged output (s), Table 7."""
    plant: MultibodyPlantConfig = field(
        default_factory=_default_plant_config)
    """For the plant model: discrete SAP, time step 1 ms."""
    simulator: SimulatorConfig = field(
        default_factory=_default_simulator_config)
    """For the continuous models, 'minimal' and 'redundant' (the plant is
    discrete and steps itself). With an explicit scheme the step is also
    capped at the loop's stability limit (``simulation.stable_step``)."""
    visualization: typing.Optional[VisualizationConfig] = None
    """Meshcat visualization of the plant; None: none."""

    def validate(self) -> "Scenario":
        """Raises LiftParameterError naming the first invalid field."""
        prefix = f"scenario {self.name!r}: "
        try:
            model = MODELS.get(self.model)
            controller = CONTROLLERS.get(self.controller)
            check_mechanism_file(model, self)
            if self.mechanism is not None:
                self.load_mechanism()
            model.check_scenario(self)
            controller.check_scenario(self)
            self.lift.validate()
            for name in ("duration", "output_period"):
                check_positive(name, getattr(self, name))
            if self.output_period > self.duration:
                raise LiftParameterError(
                    f"output_period = {self.output_period!r} is invalid: "
                    f"must be <= duration = {self.duration!r}")
            if self.initial_height is not None:
                check_height("initial_height", self.initial_height,
                             self.lift.L)
        except UserError as e:
            raise LiftParameterError(prefix + str(e)) from None
        return self

    @property
    def start_height(self) -> float:
        """The platform height at t = 0."""
        if self.initial_height is not None:
            return self.initial_height
        return CONTROLLERS.get(self.controller).start_height(self.lift)

    def load_mechanism(self):
        """The Mechanism of ``mechanism`` (validated), or None."""
        from lift_drake.mechanism import load_mechanism

        return None if self.mechanism is None else load_mechanism(
            self.mechanism)

    CONTEXT_FIELDS = ("name", "description", "initial_height", "duration",
                      "output_period", "simulator", "lift.inertia.load_mass",
                      "lift.control", "lift.physical.initial_height",
                      "lift.physical.final_height")
    """What a built diagram takes from another scenario through its
    context (``LiftDiagram.create_context``): the run's settings, the load
    mass, the controller's parameters, the start and target heights. The
    other fields shape the diagram itself."""

    def structural_difference(self, other: "Scenario") -> str | None:
        """The first field, as a dotted path, in which ``other`` differs
        from this scenario outside CONTEXT_FIELDS; None if none does."""
        from pydrake.common.yaml import yaml_dump_typed, yaml_load_data

        def flatten(data, prefix=""):
            if isinstance(data, dict):
                for key, value in data.items():
                    yield from flatten(value, f"{prefix}{key}.")
            else:
                yield prefix[:-1], data

        def fields(scenario):
            return {path: value for path, value in flatten(yaml_load_data(
                yaml_dump_typed(scenario)))
                if not any(path == f or path.startswith(f + ".")
                           for f in self.CONTEXT_FIELDS)}

        mine, theirs = fields(self), fields(other)
        for path in sorted(set(mine) | set(theirs)):
            if mine.get(path) != theirs.get(path):
                return path
        return None

    def replace(self, **changes) -> "Scenario":
        """A deep copy with some fields changed: editing the copy's nested
        parameters leaves this scenario untouched."""
        return dataclasses.replace(copy.deepcopy(self), **changes)


PAPER_CASES = ("A1", "A2", "A3", "B1", "B2", "B3")
"""Table 10: A1-A3 tune T_a on the minimal model, B1-B3 tune k_c, sigma_c
on the 3D model."""
AGREEMENT_TESTS = ("static", "dynamic")
"""Section 6.4's preliminary tests, run on every model."""


def named_scenarios() -> list[str]:
    """The names of the scenarios shipped in ``scenarios/``."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml")
                  if p.stem != "lift_paper")


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Loads a shipped scenario by name (e.g. ``B1``) or a YAML file."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = SCENARIO_DIR / f"{name_or_path}.yaml"
        if not path.is_file():
            raise ConfigError(
                f"unknown scenario {str(name_or_path)!r}: the named ones are "
                f"{', '.join(named_scenarios())}, or give a .yaml file")
    scenario = load_yaml_typed(Scenario, path)
    if scenario.name == "custom":
        scenario.name = path.stem
    if scenario.mechanism is not None:
        scenario.mechanism = str((path.parent / scenario.mechanism)
                                 .resolve())
    return scenario.validate()
