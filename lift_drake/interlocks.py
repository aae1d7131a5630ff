"""Safety functions acting in a run: the load-sensing cutout at rest and
the tilt cutout (issue 24, section 5).

Both stop the platform by holding the controller's plan still
(``LiftController.hold_motion``: the platform held at rest where the plan
had it), so they need a controller that follows a plan (``tracking``,
``valve_tracking``, ``speed_tracking``); their settings are the user's,
from the standard that applies:

* **Load sensing** (``stability.load_cutout``, kg): EN 280 and ANSI
  A92.20 ask that a load-sensing system trips after the rated load is
  reached and before 120 % of it is exceeded and, when it trips at rest,
  blocks all normal movement. At the run's start, at rest, the platform
  load is estimated from the actuator's holding force (the force into the
  model, ``load_sensing.load_estimate``: eq. 39 inverted); above the
  threshold the run does not move. Whether one threshold can meet the
  window over the height range, with the guides' friction, is the static
  question ``lift-drake stability`` answers (``lift_drake.load_sensing``).
* **Tilt cutout** (``stability.tilt_cutout``, deg; a run on wheels): the
  A92.20 tilt sensor, which cuts out raising above the allowed slope. The
  chassis's tilt (``chassis_tilt``) is read at the start and every
  ``SENSOR_PERIOD`` of simulated time; once above the limit, a raise is
  held where it is (lowering stays allowed: a descent is not cut out).

Each cutout that acts is reported as an event of the run
(``RunResult.events``), with the time and the reading.
"""

import math

from lift_drake.errors import UserError

SENSOR_PERIOD = 0.1
"""s of simulated time between two readings of the tilt sensor (the
discrete plant's check period, ``simulation.CHUNK``)."""


def check_interlocks(scenario) -> None:
    """One-line UserErrors for cutouts the scenario cannot have."""
    from lift_drake.controllers import CONTROLLERS

    config = scenario.stability
    for name in ("load_cutout", "tilt_cutout"):
        value = getattr(config, name)
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or value <= 0:
            raise UserError(f"stability.{name} = {value!r} is invalid: must "
                            "be a finite number > 0, or null for none")
        controller = CONTROLLERS.get(scenario.controller)
        if not controller.follows_plan:
            raise UserError(
                f"stability.{name} is invalid with controller "
                f"{scenario.controller!r}, which follows no plan to hold: "
                "use " + ", ".join(CONTROLLERS.names(
                    where=lambda c: c.follows_plan)))
    if config.tilt_cutout is not None and not config.on_wheels:
        raise UserError("stability.tilt_cutout is invalid without "
                        "stability.on_wheels = true: a welded base does not "
                        "tilt")


class Interlocks:
    """The cutouts of one run (the module docstring): ``at_start`` once
    the simulator is initialized, ``check`` at every sensor reading; what
    acts is appended to ``events`` (the run's)."""

    def __init__(self, lift_diagram, scenario, events: list):
        config = scenario.stability
        self.scenario = scenario
        self.controller = lift_diagram.controller
        self.model = lift_diagram.model
        self.load_cutout = config.load_cutout
        self.tilt_cutout = (None if config.tilt_cutout is None
                            else math.radians(config.tilt_cutout))
        self.raising = (scenario.lift.physical.final_height
                        > scenario.start_height)
        self.held = False
        self.events = events

    @property
    def active(self) -> bool:
        return self.load_cutout is not None or self.tilt_cutout is not None

    def _hold(self, context, event: str) -> None:
        t = context.get_time()
        self.controller.hold_motion(context, t)
        self.held = True
        self.events.append(f"t = {t:g} s: {event}: motion held")

    def at_start(self, context) -> None:
        """The load sensing's reading at rest, then the tilt sensor's."""
        if self.load_cutout is not None:
            from lift_drake.load_sensing import load_estimate

            model = self.model
            force = model.GetInputPort("control_force").Eval(
                model.GetMyContextFromRoot(context))[0]
            estimate = load_estimate(self.scenario.lift,
                                     self.scenario.start_height, force)
            if estimate > self.load_cutout:
                self._hold(context, f"the load sensing tripped at rest "
                           f"(estimate {estimate:.5g} kg above the "
                           f"threshold {self.load_cutout:g} kg)")
        self.check(context)

    def check(self, context) -> None:
        """The tilt sensor's reading: above the limit a raise is held."""
        if self.tilt_cutout is None or self.held or not self.raising:
            return
        model = self.model
        tilt = model.GetOutputPort("chassis_tilt").Eval(
            model.GetMyContextFromRoot(context))[0]
        if tilt > self.tilt_cutout:
            self._hold(context, f"the chassis tilt {math.degrees(tilt):.3g}"
                       f" deg passed the tilt cutout "
                       f"{math.degrees(self.tilt_cutout):g} deg")
