"""The lift's drives behind one contract, and their registry.

A drive is the machine between the controller and the model: a Drake
System that also derives from ``LiftDrive`` and has these named ports:

    input  ``command``         (1)  what the controller commands; its
                                    meaning is the drive's ``command_kind``
                                    (a force in N, a valve opening in
                                    [-1, 1], a motor speed in rad/s);
    input  ``actuator_state``  (2)  position and speed of the actuated
                                    coordinate, from the model (the
                                    roller's s, s' or the cylinder's l, l');
    output ``control_force``   (1)  the force on the actuated coordinate
                                    (N), into the model's input of that
                                    name;
    output ``drive_state``     (k)  its states and signals (pressures,
                                    spool, flows, current, energies:
                                    ``state_names``), recorded with every
                                    run;

and, for a controller with an anti-windup, ``limited_command`` (the
command as the drive can follow it). Every tunable value is a numeric
parameter of the context (``SetParameters``), so a sweep varies it on one
built diagram.

``DRIVES`` maps a scenario's ``drive.type`` to its class; the scenario's
``drive`` section (``DriveConfig``) has one field per drive with that
drive's settings, built from this registry, so adding a drive is one
module here and one entry below.
"""

import dataclasses
import importlib
import math
from dataclasses import dataclass, field

from lift_drake.errors import UserError, check_choice
from lift_drake.registry import Entry, Registry

COMMAND_KINDS = {"force": "a force (N)",
                 "valve": "a valve opening in [-1, 1]",
                 "speed": "a motor speed (rad/s)",
                 "current": "a motor current (A)"}
"""What a drive's ``command`` input carries, and what a controller's
``control_force`` output means (``LiftController.command_kind``)."""


class LiftDrive:
    """What every drive offers besides its ports (a mixin of the drive's
    Drake System class)."""

    label = "drive"
    """How tables and figures name the drive."""
    command_kind = "force"
    """What ``command`` carries (``COMMAND_KINDS``)."""
    state_names: tuple = ()
    """The columns of ``drive_state`` (empty: the drive records none)."""
    faults: tuple = ()
    """The fault types (``Fault.type``) the drive models besides the
    emergency stop, which ``diagram.build_diagram`` applies to every drive
    (its command held at ``neutral_command`` from then on)."""
    uses_actuator_state = True
    """False: the drive ignores the model's actuator state (the ideal
    force), which is then left unconnected."""
    applies_command = False
    """True: ``control_force`` is the command itself (the ideal force), so
    a run records it once (as the controller's)."""
    cost_factor = 1.0
    """A run's expected wall time with this drive over its time with the
    ideal force (scheduling only: ``simulation.simulate_many`` starts the
    longest runs first)."""
    headline = None
    """(``drive_state`` column, label, scale) of the signal a report plots
    beside the height (the load chamber's pressure, the motor's current);
    None: none."""

    @classmethod
    def command_for(cls, scenario) -> str:
        """What ``command`` carries for ``scenario`` (a drive whose
        settings choose it says so)."""
        return cls.command_kind

    @classmethod
    def from_scenario(cls, scenario, time_step: float = 0.0) -> "LiftDrive":
        """The drive for ``scenario``; ``time_step`` > 0: stepped with a
        discrete model of that step, 0: in continuous time."""
        raise NotImplementedError

    @classmethod
    def check_scenario(cls, scenario) -> None:
        """Raises a one-line UserError for a setting of ``scenario`` this
        drive cannot run (called by ``Scenario.validate``)."""

    def SetParameters(self, context, scenario) -> None:
        """Writes the drive's numeric parameters for ``scenario`` into
        ``context`` (a root context)."""

    def SetRestState(self, context, scenario, height: float,
                     force: float) -> None:
        """Puts the drive's states in ``context`` (a root context) at rest
        holding the lift at ``height`` with ``force`` on the actuated
        coordinate (eq. 39)."""

    @classmethod
    def warnings(cls, scenario, holding: float, where: float) -> list:
        """What is legal but probably not meant, given the force that
        holds the lift on its travel (``holding`` N at height ``where``)."""
        return []

    @classmethod
    def sizing(cls, scenario, height: float, force: float) -> dict:
        """What the drive needs to hold ``force`` (eq. 39) at ``height``
        and to move at the plan's speed there: column -> (value, unit),
        for ``lift-drake statics`` (empty: nothing beyond the force)."""
        return {}

    @classmethod
    def force_axis(cls, scenario):
        """(label, value per kN of holding force) of a quantity of the
        drive proportional to the force (a chamber's pressure, a motor's
        torque) for the statics figure's right axis; None: none."""
        return None

    @classmethod
    def fastest_rate(cls, scenario) -> float:
        """1/s: the drive's fastest mode present all along a run (its lag,
        its spool, a screw's axial mode), which bounds an explicit
        integrator's step everywhere (``simulation.stable_step`` caps the
        step there); a stiff mode the run passes through only for moments
        (an oil volume's relaxation through a valve at its steepest) is
        left to the error control. 0 for a drive without dynamics."""
        return 0.0

    batched_outputs: tuple = ()
    """The outputs that ``batch_outputs`` computes from the drive's own
    continuous state (and the actuator's), all samples at once."""
    batch_reads_command = False
    """True: ``batch_outputs`` needs the command the drive received (the
    controller's, through the emergency stop), so the controller's
    outputs are batched first; False: the drive's come first (a
    controller may feed back on them)."""

    def batch_outputs(self, context, states, actuator_state,
                      command=None) -> dict:
        """The ``batched_outputs`` at a continuous run's samples: name ->
        (N, k), from the drive's continuous states (N, n), the
        ``actuator_state`` (N, 2) there (and the ``command``, (N,), if
        ``batch_reads_command``) and the parameters in ``context`` (a root
        context), so that the run is recorded without a diagram
        evaluation per sample (``diagram.LiftDiagram.records_state``)."""
        return {}

    def neutral_command(self) -> float:
        """The command that stops the drive (an emergency stop)."""
        return 0.0

    @classmethod
    def rest_command(cls, scenario, force: float) -> float:
        """The command that holds the lift at rest with ``force`` on the
        actuated coordinate: the force itself for a force drive, the
        neutral command (a centred valve, a stopped motor) for the
        others."""
        return force if cls.command_for(scenario) == "force" else 0.0

    @classmethod
    def dead_band(cls, scenario) -> float:
        """The commands of magnitude up to this move nothing (a valve's
        spool within its overlap); 0: none. ``analysis.modes_along_run``
        leaves out the instants whose command lies there."""
        return 0.0

    @classmethod
    def operating_problem(cls, scenario, force: float) -> str:
        """Why the drive cannot hold ``force`` at rest as a linearization's
        operating point ('' if it can)."""
        return ""


@dataclass
class Fault:
    """An event of a run (scenario field ``faults``)."""

    type: str = "emergency_stop"
    """'emergency_stop': the drive's command goes to its neutral value
    (no force, the valve centred, the motor stopped and braked) from
    ``time`` on; 'hose_burst' (hydraulic drive): the line from the valve
    to the cylinder opens to the tank at ``time``."""
    time: float = 0.0
    """s."""


FAULT_TYPES = ("emergency_stop", "hose_burst")


DRIVES = Registry(
    "drive",
    Entry("force", "lift_drake.drives.force:ForceDrive",
          "the controller's force applied as it is (the paper's)"),
    Entry("servo", "lift_drake.drives.servo:ServoDrive",
          "force saturation, rate limit and first-order lag"),
    Entry("hydraulic", "lift_drake.drives.hydraulic:HydraulicDrive",
          "pump, relief, proportional valve, cylinder chambers, load "
          "holding (continuous time)"),
    Entry("electric", "lift_drake.drives.electric:ElectricDrive",
          "motor, gearbox, ball screw and holding brake, speed loop"),
)
"""The registered drives (name -> a LiftDrive class)."""


def structural_paths() -> tuple:
    """The dotted paths of the drives' settings that shape a drive's
    equations (each module's ``STRUCTURE``); the rest of ``drive`` is set
    through the context."""
    paths = []
    for name in DRIVES.names():
        module, _ = DRIVES.entry(name).factory.split(":")
        for path in getattr(importlib.import_module(module), "STRUCTURE",
                            ()):
            paths.append(f"drive.{name}.{path}")
    return tuple(paths)


def check_pairing(scenario) -> None:
    """Raises a one-line UserError unless the scenario's controller
    commands what its drive takes."""
    from lift_drake.controllers import CONTROLLERS

    drive = DRIVES.get(scenario.drive.type)
    controller = CONTROLLERS.get(scenario.controller)
    takes, gives = drive.command_for(scenario), controller.command_kind
    if takes != gives:
        fitting = CONTROLLERS.names(where=lambda c: c.command_kind == takes)
        raise UserError(
            f"controller {scenario.controller!r} commands {COMMAND_KINDS[gives]}"
            f" but drive {scenario.drive.type!r} takes "
            f"{COMMAND_KINDS[takes]}: use "
            + (f"controller {', '.join(fitting)}" if fitting else
               "another drive"))


def make_drive(scenario, time_step: float = 0.0) -> LiftDrive:
    """The drive that ``scenario.drive.type`` names, built for it."""
    return DRIVES.get(scenario.drive.type).from_scenario(scenario,
                                                         time_step)


def check_faults(scenario) -> None:
    """Raises a one-line UserError for a fault the scenario's drive does
    not model, or at a time outside the run."""
    drive = DRIVES.get(scenario.drive.type)
    for k, fault in enumerate(scenario.faults):
        check_choice(f"faults[{k}].type", fault.type, FAULT_TYPES)
        if fault.type != "emergency_stop" and fault.type not in drive.faults:
            raise UserError(
                f"faults[{k}].type = {fault.type!r} is invalid for drive "
                f"{scenario.drive.type!r}, which models "
                f"{', '.join(drive.faults) or 'only emergency_stop'}: use "
                + ", ".join(DRIVES.names(
                    where=lambda d: fault.type in d.faults)))
        if not (isinstance(fault.time, (int, float))
                and math.isfinite(fault.time) and fault.time >= 0):
            raise UserError(f"faults[{k}].time = {fault.time!r} is "
                            "invalid: must be a finite number >= 0 (s)")


def fault_times(scenario, kind: str) -> list:
    """The times of the scenario's faults of type ``kind``, sorted."""
    return sorted(f.time for f in scenario.faults if f.type == kind)


def stop_time(scenario) -> float:
    """When the first emergency stop happens (inf: none)."""
    times = fault_times(scenario, "emergency_stop")
    return times[0] if times else math.inf


def _config_class(name: str):
    """The settings dataclass of drive ``name`` (its module's
    ``CONFIG``), None if it has none."""
    module, _ = DRIVES.entry(name).factory.split(":")
    return getattr(importlib.import_module(module), "CONFIG", None)


def _make_drive_config():
    fields = [("type", str, field(default="force"))]
    for name in DRIVES.names():
        config = _config_class(name)
        if config is not None:
            fields.append((name, config, field(default_factory=config)))

    def validate(self, prefix: str = "drive"):
        check_choice(f"{prefix}.type", self.type, DRIVES.names())
        settings = getattr(self, self.type, None)
        if settings is not None:
            settings.validate(f"{prefix}.{self.type}")
        return self

    def settings(self):
        """The chosen drive's settings (None for one without)."""
        return getattr(self, self.type, None)

    config = dataclasses.make_dataclass(
        "DriveConfig", fields,
        namespace={"validate": validate, "settings": settings,
                   "__doc__": (
                       "The drive of a scenario (its field ``drive``): "
                       "``type`` a registered drive (``DRIVES``: "
                       + ", ".join(DRIVES.names()) + "), and one field "
                       "per drive holding its settings, of which the "
                       "chosen one applies: drive: {type: hydraulic, "
                       "hydraulic: {cylinder: {bore: 0.08}}}.")})
    config.__module__ = __name__       # pickled and documented as ours
    return config


DriveConfig = _make_drive_config()


def drive_config(type: str = "force", **settings) -> "DriveConfig":
    """A DriveConfig of drive ``type`` with its ``settings`` changed from
    their defaults: drive_config("servo", max_force=1e5)."""
    config = DriveConfig(type=type)
    config.validate()
    chosen = config.settings()
    for name, value in settings.items():
        if chosen is None or not hasattr(chosen, name):
            raise UserError(f"drive {type!r} has no setting {name!r}")
        setattr(chosen, name, value)
    return config.validate()


def travel_lever(scenario, height: float) -> float:
    """|dq/dh| (the actuated coordinate's travel per platform height) at
    ``height``: what turns a platform speed into the drive's."""
    lift = scenario.lift
    theta = lift.theta_of_height(height)
    lever = lift.actuator.kinematics(lift, theta)[1]
    return abs(lever) / (lift.top_height * math.cos(theta))


def planned_speed(scenario) -> float:
    """m/s: the highest platform speed the scenario's plan asks for (an
    S-curve's limit, a smoothstep's 1.5 (h_e - h_0) / T_a)."""
    lift = scenario.lift
    if scenario.tracking.plan == "s_curve":
        return scenario.tracking.limits.max_speed
    return 1.5 * abs(lift.physical.final_height
                     - lift.physical.initial_height) / \
        lift.control.actuation_time
