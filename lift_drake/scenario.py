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
import math
import typing

import numpy as np
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig
from pydrake.visualization import VisualizationConfig

from lift_drake.controllers import CONTROLLERS
from lift_drake.controllers.tracking import TrackingConfig
from lift_drake.controllers.speed import SpeedTrackingConfig
from lift_drake.controllers.valve import ValveTrackingConfig
from lift_drake.drives import (DRIVES, DriveConfig, Fault, check_faults,
                               check_pairing, structural_paths)
from lift_drake.errors import UserError
from lift_drake.models import MODELS, check_mechanism_file
from lift_drake.parameters import LiftParameterError, LiftParameters, \
    check_height, check_nonnegative, check_positive
from lift_drake.outputs import check_name
from lift_drake.paths import SCENARIO_DIR
from lift_drake.interlocks import check_interlocks
from lift_drake.stability import StabilityConfig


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


DENSE_OUTPUT_SCHEMES = ("runge_kutta5", "runge_kutta3", "bogacki_shampine3",
                        "runge_kutta2", "explicit_euler",
                        "semi_explicit_euler")
"""Drake's explicit schemes, whose dense output the continuous models'
recording uses."""
STEP_RECORDED_SCHEMES = ("radau3",)
"""Drake's implicit scheme for stiff continuous models (a hydraulic drive's
oil volumes): its dense output fails in Drake 1.51 (at a retried step, in
PiecewisePolynomial::ConcatenateInTime), so the recording interpolates its
steps' ends itself (``simulation.StepRecorder``). The first-order implicit
schemes are not offered (radau1 at accuracy 1e-6 leaves B1's h 3.6e-4 m
off over 3 s, radau3 4.2e-7 m), nor cenic (MultibodyPlants only)."""
FIXED_STEP_SCHEMES = ("runge_kutta2", "explicit_euler", "semi_explicit_euler")
"""Drake's schemes without error control: they take steps of
max_step_size (capped at the stability limit) whatever the accuracy."""
PLAUSIBLE_FORCE = 1e7
"""N: beyond this a holding or peak actuator force is warned about as
implausible (10 MN; the largest hydraulic cylinders of mobile machines
deliver a few MN, the paper's lift is held by 1.1e5 N and its case B3
peaks at 2e6 N)."""
PEAK_TO_HOLDING = 10.0
"""A run whose peak force exceeds this many times the largest holding
force of its travel is warned about (the paper's PD on a lift it was not
designed for: 38 times; on its own lift, cases A1 and B1: 7 times, B3:
18 times)."""
MAX_SAMPLES = 1_000_000
"""The most output samples a run may record (100 s at Table 7's 1 ms)."""
BYTES_PER_SAMPLE = 8 * 40
"""Memory per sample, about: the recorded columns and the plant's logged
state, 8 bytes each."""


def _round_up(x: float, digits: int = 3) -> float:
    """``x`` rounded up to ``digits`` significant digits: a suggested
    bound that is itself valid."""
    exponent = math.floor(math.log10(x)) - digits + 1
    return math.ceil(x / 10**exponent) * 10**exponent


def _round_down(x: float, digits: int = 3) -> float:
    exponent = math.floor(math.log10(x)) - digits + 1
    return math.floor(x / 10**exponent) * 10**exponent


def check_simulator_config(config: SimulatorConfig) -> None:
    """Raises a one-line UserError for a SimulatorConfig Drake would fail
    on deep inside a run."""
    from pydrake.systems.analysis import GetIntegrationSchemes

    schemes = GetIntegrationSchemes()
    if config.integration_scheme not in schemes:
        raise UserError(
            f"simulator.integration_scheme = {config.integration_scheme!r} "
            f"is invalid: must be one of Drake's {', '.join(schemes)}")
    if config.use_error_control and not (
            math.isfinite(config.accuracy) and 0 < config.accuracy < 1):
        raise UserError(f"simulator.accuracy = {config.accuracy!r} is "
                        "invalid: must lie in (0, 1) (Table 7: 1e-8)")
    check_positive("simulator.max_step_size", config.max_step_size)
    check_nonnegative("simulator.target_realtime_rate",
                      config.target_realtime_rate)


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
    controller_blocks: str = "auto"
    """How the paper's controller is built: 'auto' (on the SAP plant its
    two laws as Drake's C++ SymbolicVectorSystems, their values numeric
    parameters of the context: no Python per step, the same numbers as
    the LeafSystems to the last bit; on the continuous models the
    LeafSystems), 'leaf_systems' (the Python LeafSystems
    SmoothstepFeedforward and PdFeedback on every model) or 'primitives'
    (Drake's C++ TrajectorySource and MultilayerPerceptron; equal to
    round-off, the feedforward's values kept in the system)."""
    redundant_method: str = "augmented"
    """For the redundant model, how q'' is solved: 'augmented' (eq. 164 as
    it stands, solved in its band) or 'partitioned' (the same equations in
    the GCP partition, equal to round-off and no faster since the band's
    fill; see RedundantFormulation.accelerations)."""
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
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    """For the ``tracking`` controller (and the other controllers that
    follow a plan): the plan and the integral term."""
    valve_tracking: ValveTrackingConfig = field(
        default_factory=ValveTrackingConfig)
    """For the ``valve_tracking`` controller of the hydraulic drive."""
    speed_tracking: SpeedTrackingConfig = field(
        default_factory=SpeedTrackingConfig)
    """For the ``speed_tracking`` controller of the electric drive."""
    drive: DriveConfig = field(default_factory=DriveConfig)
    """The machine between controller and lift (``lift_drake.drives``):
    the ideal force of the paper by default; a servo (force saturation,
    rate limit, lag), a hydraulic circuit or an electric ball-screw
    drive."""
    faults: list[Fault] = field(default_factory=list)
    """Events of the run: an emergency stop, a hose burst
    (``drives.Fault``)."""
    stability: StabilityConfig = field(default_factory=StabilityConfig)
    """The chassis and the load cases of ``lift-drake stability``
    (``lift_drake.stability``; illustrative defaults, the standard's
    values the user's). With ``on_wheels`` the SAP plant's runs stand
    the lift on that chassis (``lift_drake.chassis``)."""
    record_loads: bool = False
    """Record the joints' forces (``lift_drake.loads``) with the run:
    the models that give them (the redundant model) add their
    ``load_outputs`` to the recorded signals."""
    closure_tolerance: float = 1e-3
    """The largest loop-closure gap (m) a run of a model with closures may
    reach before it is stopped as failed: 18 times the SAP plant's gap at
    the force peak of case B1 at 1 ms (5.5e-5 m) and a millimetre, a fault
    one would see on a real lift. The plant at 20 ms opens its closures
    by 0.42 m."""

    def validate(self) -> "Scenario":
        """Raises LiftParameterError naming the first invalid field."""
        prefix = f"scenario {self.name!r}: "
        try:
            check_name("name", self.name)
            model = MODELS.get(self.model)
            controller = CONTROLLERS.get(self.controller)
            check_mechanism_file(model, self)
            if self.mechanism is not None:
                self.load_mechanism()
            model.check_scenario(self)
            self.stability.validate()
            check_interlocks(self)
            if self.stability.on_wheels and not model.on_wheels:
                raise UserError(
                    f"stability.on_wheels = true is invalid for model "
                    f"{self.model!r}, whose base is welded to the world: use "
                    + ", ".join(MODELS.names(where=lambda m: m.on_wheels)))
            if self.lift.actuator.type not in model.actuator_types:
                raise UserError(
                    f"lift.actuator.type = {self.lift.actuator.type!r} is "
                    f"invalid for model {self.model!r}, which builds "
                    f"{', '.join(model.actuator_types)}: use "
                    + ", ".join(MODELS.names(where=lambda m: (
                        self.lift.actuator.type in m.actuator_types))))
            if model.max_stages is not None and \
                    self.lift.stages > model.max_stages:
                raise UserError(
                    f"lift.geometry.stages = {self.lift.stages} is invalid "
                    f"for model {self.model!r}, which builds at most "
                    f"{model.max_stages} stage(s): use "
                    + ", ".join(MODELS.names(
                        where=lambda m: m.max_stages is None)))
            if self.record_loads and not model.gives_loads:
                raise UserError(
                    f"record_loads is invalid for model {self.model!r}, "
                    "which gives no joint forces: use one of "
                    + ", ".join(MODELS.names(
                        where=lambda m: m.gives_loads)))
            controller.check_scenario(self)
            self.drive.validate()
            check_pairing(self)
            check_faults(self)
            self.lift.validate()
            if not self.lift.load.is_rigid and not model.tilting_load:
                raise UserError(
                    f"lift.load.tilt_stiffness = "
                    f"{self.lift.load.tilt_stiffness:g} N m/rad is invalid "
                    f"for model {self.model!r}, whose load is welded to a "
                    "rigid platform (inf only): a tilting load needs "
                    + ", ".join(MODELS.names(
                        where=lambda m: m.tilting_load)))
            for name in ("duration", "output_period", "closure_tolerance"):
                check_positive(name, getattr(self, name))
            if self.output_period > self.duration:
                raise LiftParameterError(
                    f"output_period = {self.output_period!r} is invalid: "
                    f"must be <= duration = {self.duration!r}")
            # As many as simulation.output_times gives.
            samples = math.floor(self.duration / self.output_period
                                 + 1e-9) + 1
            if samples > MAX_SAMPLES:
                gib = samples * BYTES_PER_SAMPLE / 2**30
                period = _round_up(self.duration / (MAX_SAMPLES - 1))
                raise LiftParameterError(
                    f"duration = {self.duration!r} s with output_period = "
                    f"{self.output_period!r} s gives {samples:,.0f} samples "
                    f"(about {gib:,.1f} GiB): at most {MAX_SAMPLES:,} (e.g. "
                    f"output_period = {period:g} s, or duration <= "
                    f"{_round_down(self.output_period * (MAX_SAMPLES - 1)):g}"
                    " s)")
            check_simulator_config(self.simulator)
            schemes = DENSE_OUTPUT_SCHEMES + STEP_RECORDED_SCHEMES
            if not model.is_discrete and self.simulator.integration_scheme \
                    not in schemes:
                raise UserError(
                    "simulator.integration_scheme = "
                    f"{self.simulator.integration_scheme!r} is invalid for "
                    f"model {self.model!r}: one of {', '.join(schemes)} "
                    "(the schemes whose steps the recording can "
                    "interpolate)")
            if self.initial_height is not None:
                check_height("initial_height", self.initial_height,
                             self.lift.top_height)
            DRIVES.get(self.drive.type).check_scenario(self)
        except UserError as e:
            raise LiftParameterError(prefix + str(e)) from None
        return self

    def warnings(self) -> list[str]:
        """What is legal but probably not what the user meant."""
        notes = []
        if not MODELS.get(self.model).is_discrete and \
                self.simulator.integration_scheme in FIXED_STEP_SCHEMES:
            notes.append(
                f"simulator.integration_scheme = "
                f"{self.simulator.integration_scheme!r} has no error control: "
                "it takes fixed steps of max_step_size (capped at the loop's "
                "stability limit) and ignores accuracy, so its error is not "
                "bounded; runge_kutta5 is the default")
        from lift_drake.design import peak_holding_force

        holding, where = peak_holding_force(
            self.lift, self.start_height, self.lift.physical.final_height)
        if holding > PLAUSIBLE_FORCE:
            notes.append(
                f"the force that holds the lift reaches {holding:.4g} N "
                f"(eq. 39) at h = {where:g} m, beyond {PLAUSIBLE_FORCE:g} N, "
                "more than a scissor lift's actuator plausibly delivers: "
                f"check lift.inertia.load_mass = "
                f"{self.lift.inertia.load_mass:g} kg and "
                f"lift.geometry.stages = {self.lift.stages}")
        notes += DRIVES.get(self.drive.type).warnings(self, holding, where)
        T_a = self.lift.control.actuation_time
        if self.duration <= T_a:
            notes.append(
                f"duration = {self.duration:g} s ends before the motion "
                f"(T_a = {T_a:g} s): the steady-state error and settling "
                "time are not meaningful")
        elif self.duration < T_a + self.settling_allowance():
            notes.append(
                f"duration = {self.duration:g} s ends before the lift "
                f"settles after its motion (T_a = {T_a:g} s plus "
                f"{self.settling_allowance():.2f} s, the 2 % settling time "
                "of the loop's slowest pole): the steady-state error and "
                "settling time are not meaningful")
        return notes

    def loop_poles(self) -> np.ndarray:
        """Poles (rad/s) of the loop linearized at theta_e (eqs. 68-71)
        with the controller's gains (``LiftController.linear_gains``): what
        bounds an integrator's or a plant's step, and the settling."""
        from lift_drake.design import linearize_at

        lift = self.lift
        k, sigma = CONTROLLERS.get(self.controller).linear_gains(lift)
        return linearize_at(lift, lift.theta_e, k, sigma).poles

    def settling_allowance(self) -> float:
        """4 / |slowest pole| (s): the 2 % settling time of the loop
        (``loop_poles``); 0 if that loop is not stable."""
        poles = self.loop_poles()
        if not np.all(poles.real < 0):
            return 0.0
        return 4.0 / float(np.min(np.abs(poles.real)))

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
                      "lift.physical.final_height", "drive.servo",
                      "drive.hydraulic", "drive.electric", "valve_tracking",
                      "speed_tracking", "stability.wind",
                      "stability.manual_force", "stability.rail_height",
                      "stability.overload_factor", "stability.placements",
                      "stability.directions", "stability.heights",
                      "stability.required_margin",
                      "stability.sensing_trip_factor",
                      "stability.load_cutout", "stability.tilt_cutout")
    """What a built diagram takes from another scenario through its
    context (``LiftDiagram.create_context``): the run's settings, the load
    mass, the controller's parameters, the start and target heights, the
    drives' numeric settings (and the static stability's load cases,
    which no diagram uses). The other fields shape the diagram itself
    (the chassis and the slopes, when the lift stands on its wheels),
    and so do the drives' ``structural_paths`` (a cylinder's acting, a
    supply's type, ...)."""

    def structure(self) -> dict:
        """Dotted path -> repr of every value outside CONTEXT_FIELDS: what
        shapes the diagram. Read from the attributes, not by a YAML round
        trip: it runs for every case of a sweep (a dump and a load cost ~20
        ms a scenario)."""
        skip = set(self.CONTEXT_FIELDS)

        def names(data):
            """The fields of a dataclass or of a Drake config struct
            (``__fields__``); None for a value."""
            if dataclasses.is_dataclass(data):
                return [f.name for f in dataclasses.fields(data)]
            if hasattr(type(data), "__fields__"):
                return [f.name for f in type(data).__fields__]
            return None

        def flatten(data, prefix, out):
            keys = names(data)
            if keys is None:
                out[prefix[:-1]] = repr(data)
                return
            for key in keys:
                # A skipped field's own path is met before any of its
                # sub-fields: one set lookup per level.
                path = prefix + key
                if path not in skip:
                    flatten(getattr(data, key), path + ".", out)

        out = {}
        flatten(self, "", out)
        for path in STRUCTURAL_PATHS:     # inside a context field
            value = self
            for part in path.split("."):
                value = getattr(value, part)
            out[path] = repr(value)
        return out

    def structural_difference(self, other: "Scenario",
                              mine: dict | None = None) -> str | None:
        """The first field, as a dotted path, in which ``other`` differs
        from this scenario outside CONTEXT_FIELDS; None if none does.
        ``mine``: this scenario's ``structure()``, if known."""
        mine = self.structure() if mine is None else mine
        theirs = other.structure()
        if mine == theirs:
            return None
        return next(path for path in sorted(set(mine) | set(theirs))
                    if mine.get(path) != theirs.get(path))

    def replace(self, **changes) -> "Scenario":
        """A deep copy with some fields changed: editing the copy's nested
        parameters leaves this scenario untouched."""
        return dataclasses.replace(copy.deepcopy(self), **changes)


STRUCTURAL_PATHS = structural_paths()
"""The drives' settings that shape their equations (``structure``)."""


PAPER_CASES = ("A1", "A2", "A3", "B1", "B2", "B3")
"""Table 10: A1-A3 tune T_a on the minimal model, B1-B3 tune k_c, sigma_c
on the 3D model."""
AGREEMENT_TESTS = ("static", "dynamic")
"""Section 6.4's preliminary tests, run on every model."""


def named_scenarios() -> list[str]:
    """The names of the scenarios shipped in ``scenarios/``."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml")
                  if p.stem != "lift_paper")


def load_scenario(name_or_path: str | Path,
                  folder: str | Path | None = None) -> Scenario:
    """Loads a shipped scenario by name (e.g. ``B1``) or a YAML file (a
    relative one from ``folder`` when given: a specification's own)."""
    from lift_drake.io import load_named_yaml

    path = Path(name_or_path)
    if folder is not None and path.suffix in (".yaml", ".yml") and \
            not path.is_absolute():
        name_or_path = Path(folder) / path
    scenario, path = load_named_yaml(Scenario, name_or_path, SCENARIO_DIR,
                                     "scenario", exclude=("lift_paper",))
    if scenario.mechanism is not None:
        scenario.mechanism = str((path.parent / scenario.mechanism)
                                 .resolve())
    return scenario.validate()
