"""The lift's controllers behind one contract, and their registry.

A controller is a Drake Diagram that also derives from ``LiftController``
and has these named ports:

    input  ``actuator_state``  (2)  the model's actuated coordinate and speed;
    output ``control_force``   (1)  the actuator's force F_c (N);

and any signals it wants recorded with every run, listed in
``logged_outputs`` (the paper's controller: ``feedforward_force``,
``feedback_force``). Its tunable values (gains, T_a, the start and target
forces and positions) are numeric parameters of its context, written by
``SetParameters`` from a ``LiftParameters``, so a gain sweep reuses one
built diagram.

``CONTROLLERS`` maps a scenario's ``controller`` name to its class, built by
the class method ``from_scenario(scenario)``. Adding a controller is one
module here and one entry below.
"""

from lift_drake.registry import Entry, Registry


class LiftController:
    """What every controller offers besides its ports (a mixin of the
    controller's Drake Diagram class)."""

    logged_outputs: tuple = ()
    """Output port names recorded with every run (besides control_force)."""
    command_kind = "force"
    """What ``control_force`` commands (``drives.COMMAND_KINDS``): a force
    for a force drive, a valve opening for the hydraulic one, a motor
    speed for the electric one; the scenario's drive must take it."""
    peak_force_advice = ""
    """What to say when a run of this controller peaks far above the
    holding force (``RunResult.warnings``): why it does, what to use
    instead."""
    feedback_inputs: tuple = ()
    """Input ports besides actuator_state, each wired by ``build_diagram``
    to the drive's output of that name: ``limited_command`` (the command
    as the drive can follow it, for an anti-windup), ``drive_state`` (its
    pressures, currents ...)."""

    @classmethod
    def from_scenario(cls, scenario) -> "LiftController":
        raise NotImplementedError

    @classmethod
    def check_scenario(cls, scenario) -> None:
        """Raises a one-line UserError for a setting of ``scenario`` this
        controller cannot run (called by ``Scenario.validate``)."""

    @classmethod
    def start_height(cls, lift) -> float:
        """Where a run of this controller starts by default: at rest at the
        lift's initial height h_0."""
        return lift.physical.initial_height

    @classmethod
    def linear_gains(cls, lift) -> tuple[float, float]:
        """(stiffness, damping) the controller adds about the target, in
        force per actuator displacement and speed: the loop's linearization
        (eqs. 68-71) that bounds an explicit integrator's step."""
        raise NotImplementedError

    def reference_end(self, lift) -> float:
        """When the controller's reference stops moving (s): from then on
        the loop rests at the target, the operating point of its
        linearization (``lift_drake.analysis``). The paper's: T_a."""
        return lift.control.actuation_time

    def SetParameters(self, context, lift, scenario=None) -> None:
        """Writes the controller's parameters for ``lift`` into the
        controller's part of ``context`` (a root context); ``scenario``,
        when given, for a controller whose parameters come from more than
        the lift (a valve controller's, from its drive)."""
        raise NotImplementedError

    @classmethod
    def motion_plan(cls, scenario):
        """The platform's h(t) the controller aims at, as a
        PiecewisePolynomial: by default eq. 8's smoothstep from h_0 to h_e
        over T_a, the shape the paper's feedforward follows."""
        from lift_drake.controllers.plans import smoothstep_plan

        lift = scenario.lift
        return smoothstep_plan(lift.physical.initial_height,
                               lift.physical.final_height,
                               lift.control.actuation_time)

    follows_plan = False
    """True: the controller follows a platform plan (a
    ``plans.PlanReference`` as ``_plan``), which ``hold_motion`` can hold
    still."""

    def hold_motion(self, context, time: float) -> None:
        """Holds the platform still from ``time`` on, where the
        controller's plan had it then: a safety function's cutout
        (``lift_drake.interlocks``); for ``follows_plan`` controllers."""
        self._plan.hold(context, time)

    batched_outputs: tuple = ()
    """The outputs that ``batch_outputs`` computes: those that are
    functions of time, ``actuator_state`` and the ``feedback_inputs``
    alone (none of a controller with state of its own)."""

    def batch_outputs(self, context, times, signals) -> dict:
        """The ``batched_outputs`` at ``times`` (N,) given the recorded
        ``signals`` there (name -> (N, k): ``actuator_state`` and the
        drive's ``feedback_inputs``), as name -> (N, 1), from the
        parameters in ``context`` (a root context): a run is then
        recorded without an evaluation of the controller per sample."""
        return {}


CONTROLLERS = Registry(
    "controller",
    Entry("feedforward_feedback",
          "lift_drake.controllers.paper:PaperController",
          "the paper's smoothstep feedforward + PD feedback (eq. 60)"),
    Entry("tracking", "lift_drake.controllers.tracking:TrackingController",
          "PD(+I) on the error from a planned motion, plus the minimal "
          "model's inverse dynamics along it"),
    Entry("valve_tracking",
          "lift_drake.controllers.valve:ValveTrackingController",
          "the tracking controller's plans as a hydraulic valve command: "
          "flow feedforward, position and pressure feedback"),
    Entry("speed_tracking",
          "lift_drake.controllers.speed:SpeedTrackingController",
          "the tracking controller's plans as a motor speed command for "
          "the electric drive"),
    Entry("equilibrium_force",
          "lift_drake.controllers.paper:EquilibriumForceController",
          "the paper's controller switched off at F_e (Section 6.4 static "
          "test)"),
)
"""The registered controllers (name -> a LiftController class)."""


def make_controller(scenario) -> LiftController:
    """The controller that ``scenario.controller`` names."""
    return CONTROLLERS.get(scenario.controller).from_scenario(scenario)
