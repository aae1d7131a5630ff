"""Assembly of the closed-loop diagram around any model (Figure 12).

    controller ── command ──> drive ── control_force ──> model
       ^  ^──────── drive_state, limited_command ┘          │
       └─────────────────── actuator_state ─────────────────┘

``build_diagram(scenario)`` takes the model, the controller and the drive
that the scenario names from their registries (``lift_drake.models.MODELS``,
``lift_drake.controllers.CONTROLLERS``, ``lift_drake.drives.DRIVES``) and
wires them by their port names; it has no branch on any name. An
emergency stop (``faults``) holds the drive's command at its neutral value
from its time on. The signals recorded with every run are the model's
``lift_state``, ``actuator_state`` and ``extra_outputs``, the controller's
``control_force`` (its command) and ``logged_outputs``, and a drive's
``applied_force`` (its ``control_force``) and ``drive_state``:

* a discrete model (the SAP plant) is recorded by loggers every output
  period as it steps; outputs that the model computes from its own state
  (``LiftModel.batch_outputs``) are evaluated from its logged state after
  the run, all samples at once;
* a continuous model (minimal, redundant) is not logged while it runs (a
  logger's periodic publish would cap the integrator's step at the output
  period): the diagram's ``recorded`` output port, all the signals side by
  side, is evaluated afterwards on a context set from the integrator's dense
  output at each output time (``lift_drake.simulation``); the outputs a
  model batches are computed from its state, recorded the same way.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, Multiplexer

from lift_drake.controllers import LiftController, make_controller
from lift_drake.drives import make_drive, stop_time
from lift_drake.errors import UserError
from lift_drake.models import (ACTUATOR_STATE_NAMES, LIFT_STATE_NAMES,
                               LiftModel, make_model, model_class)
from lift_drake.scenario import Scenario
from lift_drake.scalars import stateless_laws


@dataclass
class Signal:
    """One recorded signal: an output port and the names of its entries."""

    name: str
    port: object
    columns: tuple


@dataclass
class LiftDiagram:
    """A built closed loop and the handles needed to run and read it."""

    diagram: object
    scenario: Scenario
    model: LiftModel
    controller: LiftController
    signals: list = field(default_factory=list)
    """The recorded Signals, in column order."""
    loggers: dict = field(default_factory=dict)
    """Discrete models: signal name (or 'model_state') -> VectorLogSink."""
    batched: tuple = ()
    """The signals computed from the model's recorded state by
    ``model.batch_outputs``, all samples at once."""
    controller_batched: tuple = ()
    """The signals computed afterwards by ``controller.batch_outputs``
    from the recorded times and actuator states (functions of those
    alone: neither logged nor evaluated per sample)."""
    state_period: float = 0.0
    """s: > 0, a discrete model's state is logged at its steps of this
    period, longer than the samples' (``output_period``): the samples are
    read off them. 0: everything is logged at every sample."""
    drive_batched: tuple = ()
    """The signals computed by ``drive.batch_outputs`` from the drive's
    continuous states (a continuous run that ``records_state``)."""
    records_state: bool = False
    """True: every signal is batched (the model's, the drive's and the
    controller's), so a continuous run's samples come from the dense
    output's states (the model's through its ``state_of_continuous``,
    the drive's as they are: ``state_indices``), with no evaluation of
    the diagram per sample."""
    state_indices: dict = field(default_factory=dict)
    """'model', 'drive' -> the indices of their continuous states in the
    diagram's (``records_state``)."""
    emergency_stop: tuple | None = None
    """(time, neutral command) of the emergency stop between controller
    and drive, or None."""
    drive: object = None
    """The drive between controller and model (``lift_drake.drives``)."""
    _structure: dict | None = None

    def drive_command(self, times, command) -> np.ndarray:
        """The command the drive received at ``times`` given the
        controller's ``command`` there (N,): the neutral command from an
        emergency stop's time on (``EmergencyStop``)."""
        if self.emergency_stop is None:
            return command
        time, neutral = self.emergency_stop
        return np.where(times >= time, neutral, command)

    @property
    def is_discrete(self) -> bool:
        return self.model.is_discrete

    def structural_difference(self, scenario: Scenario) -> str | None:
        """``Scenario.structural_difference`` from the built scenario, whose
        structure is read once."""
        if self._structure is None:
            self._structure = self.scenario.structure()
        return self.scenario.structural_difference(scenario, self._structure)

    def create_context(self, scenario: Scenario | None = None):
        """A context at the start of ``scenario`` (default: the one built):
        its load mass and controller parameters set, at rest at its start
        height, all loops closed, t = 0. ``scenario`` may differ from the
        built one only in ``Scenario.CONTEXT_FIELDS``."""
        scenario = self.scenario if scenario is None else scenario.validate()
        difference = None if scenario is self.scenario else \
            self.structural_difference(scenario)
        if difference is not None:
            raise UserError(
                f"scenario {scenario.name!r} differs from the diagram's in "
                f"{difference}, which shapes the diagram: build a new one "
                "(only these are set through the context: "
                f"{', '.join(Scenario.CONTEXT_FIELDS)})")
        from lift_drake.design import equilibrium_force_at_height

        context = self.diagram.CreateDefaultContext()
        self.model.SetLiftParameters(context, scenario.lift)
        self.controller.SetParameters(context, scenario.lift, scenario)
        self.model.SetRestState(context, scenario.start_height)
        # At rest the drive holds the lift (eq. 39).
        self.drive.SetParameters(context, scenario)
        self.drive.SetRestState(
            context, scenario, scenario.start_height,
            equilibrium_force_at_height(scenario.lift,
                                        scenario.start_height))
        return context


def build_diagram(scenario: Scenario, meshcat=None) -> LiftDiagram:
    """Builds the closed-loop diagram of ``scenario`` (validated first).

    ``meshcat``: a ``pydrake.geometry.Meshcat`` to draw the model in, used
    with ``scenario.visualization`` (a default VisualizationConfig if that is
    None); a model without geometry ignores it.
    """
    scenario.validate()
    builder = DiagramBuilder()
    # Beside a discrete model (the SAP plant) the controller and the drive
    # are built for a diagram stepped at its period (scalars.stateless_laws:
    # symbolic laws without state, integrators stepped with the plant),
    # and again for continuous time if they still have continuous states;
    # the model's own laws follow.
    discrete = model_class(scenario.model).is_discrete
    time_step = scenario.plant.time_step if discrete else 0.0

    def controller_and_drive():
        return make_controller(scenario), make_drive(scenario, time_step)

    with stateless_laws(time_step or None):
        controller, drive = controller_and_drive()
    continuous = not discrete or (controller.num_continuous_states()
                                  + drive.num_continuous_states()) > 0
    if continuous:
        controller, drive = controller_and_drive()
    laws = None if continuous else time_step
    with stateless_laws(laws):
        model = make_model(scenario, meshcat)
    assert continuous or model.num_continuous_states() == 0, \
        f"the discrete model {scenario.model!r} has continuous states"
    controller = builder.AddSystem(controller)
    model = builder.AddSystem(model)
    drive = builder.AddNamedSystem("drive", drive)
    builder.Connect(model.GetOutputPort("actuator_state"),
                    controller.GetInputPort("actuator_state"))
    if drive.uses_actuator_state:
        builder.Connect(model.GetOutputPort("actuator_state"),
                        drive.GetInputPort("actuator_state"))
    command = controller.GetOutputPort("control_force")
    stop = None
    if math.isfinite(stop_time(scenario)):
        stop = (stop_time(scenario), drive.neutral_command())
        with stateless_laws(laws):
            gate = builder.AddNamedSystem("emergency_stop",
                                          EmergencyStop(*stop))
        builder.Connect(command, gate.get_input_port())
        command = gate.get_output_port()
    builder.Connect(command, drive.GetInputPort("command"))
    applied = drive.GetOutputPort("control_force")
    builder.Connect(applied, model.GetInputPort("control_force"))
    for name in controller.feedback_inputs:   # limited_command, drive_state
        builder.Connect(drive.GetOutputPort(name),
                        controller.GetInputPort(name))

    signals = [Signal("lift_state", model.GetOutputPort("lift_state"),
                      LIFT_STATE_NAMES),
               Signal("actuator_state", model.GetOutputPort("actuator_state"),
                      ACTUATOR_STATE_NAMES)]
    signals += [Signal(name, model.GetOutputPort(name), tuple(columns))
                for name, columns in model.extra_outputs.items()]
    if scenario.record_loads:
        signals += [Signal(name, model.GetOutputPort(name), tuple(columns))
                    for name, columns in model.load_outputs.items()]
    signals += [Signal(name, controller.GetOutputPort(name), (name,))
                for name in (*controller.logged_outputs, "control_force")]
    if not drive.applies_command:
        signals.append(Signal("applied_force", applied, ("applied_force",)))
    if drive.state_names:
        signals.append(Signal("drive_state", drive.GetOutputPort(
            "drive_state"), tuple(drive.state_names)))
    result = LiftDiagram(
        diagram=None, scenario=scenario, model=model, controller=controller,
        signals=signals, drive=drive, emergency_stop=stop)

    result.batched = tuple(s.name for s in signals
                           if s.name in model.batched_outputs)
    # Computed afterwards from the recorded times, actuator states and
    # the drive's signals the controller feeds back on.
    names = {s.name for s in signals}
    if set(controller.feedback_inputs) <= names:
        result.controller_batched = tuple(
            s.name for s in signals if s.name in controller.batched_outputs
            and s.port.get_system() is controller)
    records_state = False
    if model.is_discrete:
        # Logged at every sample (or at the plant's steps: state_period):
        # the model's state, when it batches some signals, and the
        # signals no one batches.
        logged = [s for s in signals if s.name not in result.batched
                  and s.name not in result.controller_batched]
        result.state_period = state_log_period(
            scenario, bool(result.batched) and not logged)
        period = result.state_period or scenario.output_period
        if result.batched:
            result.loggers["model_state"] = LogVectorOutput(
                model.GetOutputPort("state"), builder, period)
        for signal in logged:
            result.loggers[signal.name] = LogVectorOutput(
                signal.port, builder, period)
        for name, logger in result.loggers.items():
            logger.set_name(f"log_{name}")
    else:
        # Every signal batched (the drive's from its own states) and the
        # model's samples from its continuous states: the samples come
        # from the dense output alone (records_state). Else evaluated at
        # every sample: the signals no one batches, then (when the model
        # batches some) the model's state.
        # A drive batched from the command needs the controller's first.
        drive_batched = tuple(
            s.name for s in signals if s.port.get_system() is drive
            and s.port.get_name() in drive.batched_outputs) if (
            not drive.batch_reads_command
            or "control_force" in result.controller_batched) else ()
        records_state = bool(result.batched) and names == {
            *result.batched, *result.controller_batched, *drive_batched} \
            and model.state_of_continuous(np.zeros(
                (1, model.num_continuous_states()))) is not None
        result.drive_batched = drive_batched if records_state else ()
        ports = [s.port for s in signals if s.name not in result.batched
                 and s.name not in result.controller_batched
                 and s.name not in result.drive_batched]
        if result.batched:
            ports.append(model.GetOutputPort("state"))
        recorded = builder.AddNamedSystem("recorded", Multiplexer(
            [port.size() for port in ports]))
        for k, port in enumerate(ports):
            builder.Connect(port, recorded.get_input_port(k))
        builder.ExportOutput(recorded.get_output_port(), "recorded")
    result.diagram = builder.Build()
    if records_state:
        result.records_state = True
        result.state_indices = _continuous_state_indices(
            result.diagram, {"model": model, "drive": drive})
    result.diagram.set_name(f"lift_{scenario.model}_{scenario.name}")
    return result


def _continuous_state_indices(diagram, systems: dict) -> dict:
    """name -> the indices of ``systems``' continuous states in
    ``diagram``'s (read off a context whose state is its own indices)."""
    context = diagram.CreateDefaultContext()
    context.SetContinuousState(
        np.arange(diagram.num_continuous_states(), dtype=float))
    return {name: system.GetMyContextFromRoot(context)
            .get_continuous_state_vector().CopyToVector().astype(int)
            for name, system in systems.items()}


def state_log_period(scenario: Scenario, only_state: bool) -> float:
    """s: the period at which a discrete model's state is logged instead
    of at every sample (``LiftDiagram.state_period``), or 0. Its plant's
    time step, where that is longer than the samples' period and the
    state is all there is to log (``only_state``): the plant holds its
    state between its steps, so the samples are read off the steps'
    logs (``simulation._record_logged``) and the simulator does not stop
    at each sample as well (B1 at 1.8 ms, samples every 1 ms: 16 % of the
    run's user-space instructions)."""
    step = scenario.plant.time_step
    return step if only_state and step > scenario.output_period else 0.0


def EmergencyStop(time: float, neutral: float):
    """The command as it is before ``time`` and ``neutral`` from then on
    (a ``SymbolicVectorSystem``: no Python per evaluation)."""
    from pydrake.symbolic import Variable, if_then_else

    from lift_drake.scalars import symbolic_function

    t, u = Variable("t"), Variable("u")
    return symbolic_function([u], [if_then_else(t >= time, neutral, u)],
                             time=t)


def diagram_graphviz(lift_diagram: LiftDiagram) -> str:
    """The diagram's Graphviz source (Drake's GetGraphvizString), depth 2:
    the controller's blocks, the model's systems and the loggers (our
    Figure 12)."""
    return lift_diagram.diagram.GetGraphvizString(max_depth=2)
