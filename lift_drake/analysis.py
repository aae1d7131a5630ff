"""Linear analysis of any closed loop through Drake's ``Linearize``.

The operating point is the loop at rest at the target h_e once the
controller's reference has stopped (``LiftController.reference_end``),
with the actuator (when the scenario has one) holding the eq. (39) force
inside its limits. Three linearizations, all by ``Linearize`` (AutoDiffXd
through every block):

* the whole closed loop (``build_diagram``): its poles;
* the *plant side* (actuator model, if any, and the lift model) from the
  force command to ``actuator_state``, and the *controller side* (the
  controller, its anti-windup fed its own command: the actuator is not
  saturated at the operating point) from ``actuator_state`` to the
  command. Broken there, the loop transfer is

      L(s) = -C(s) P(s)      (negative-feedback convention),

  whose gain and phase margins and Bode plot this module computes. The
  series connection of the two sides is closed again as a check: its
  poles must be those of the whole loop.

Gain margins: the loop is closed with K L(s); the closed loop is stable
for K in (gain_margin_low, gain_margin_high), the ends taken from the
Nyquist plot's crossings of the negative real axis (K = -1 / L(j w)) and
confirmed by the eigenvalues of the scaled loop. The paper's lift is open
loop unstable (eq. 71 with k_c = 0 is negative), so the loop has a lower
gain margin below 1 and no upper one. Phase margin: 180 deg + arg L(j w_c)
at each crossover |L(j w_c)| = 1, the smallest; the delay margin is the
phase margin over w_c, the pure delay (a valve's dead time) the loop
tolerates. ``design.closed_form_margins`` gives the same from eqs. 69-71
for the paper's PD on the minimal model.
"""

import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np
from pydrake.systems.framework import (DiagramBuilder, InputPortSelection,
                                       OutputPortSelection)
from pydrake.systems.primitives import Linearize

from lift_drake.drives import DRIVES
from lift_drake.errors import UserError
from lift_drake.models import LIFT_STATE_NAMES

FREQUENCIES = np.logspace(-3, 5, 3201)
"""rad/s: the grid on which crossings are located (then refined)."""


@dataclass
class StateSpace:
    """x' = A x + B u, y = C x + D u (one side of the loop)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    def reduced(self) -> "StateSpace":
        """Without the states nothing depends on (zero columns of A and
        C: an integrator whose gain is 0), which only add a pole at 0
        that no input excites and no output sees."""
        used = np.any(self.A, axis=0) | np.any(self.C, axis=0)
        return StateSpace(self.A[np.ix_(used, used)], self.B[used],
                          self.C[:, used], self.D)

    def response(self, omega: np.ndarray) -> np.ndarray:
        """G(j w) for each w: an array (len(omega), n_y, n_u)."""
        n = self.A.shape[0]
        out = np.empty((len(omega), *self.D.shape), complex)
        for k, w in enumerate(omega):
            if n == 0:
                out[k] = self.D
            else:
                out[k] = self.C @ np.linalg.solve(
                    1j * w * np.eye(n) - self.A, self.B) + self.D
        return out


ALONG_POINTS = 24
"""Instants of the motion at which ``modes_along_run`` freezes the loop."""


@dataclass
class FrozenModes:
    """The closed loop linearized about its state at one instant of a run
    (``modes_along_run``)."""

    time: float
    """s."""
    height: float
    """m: the platform's height h there."""
    growth: float
    """1/s: the largest real part of its poles."""
    grows: bool
    """``growth`` is more than 1 / the run's duration: a mode that grows
    e-fold within the run. A slower one is a drift, not a ringing: at the
    end of B1_hydraulic's raise, its valve entering the dead band, a real
    pole sits at +8e-6 1/s."""
    frequency: float
    """Hz of the least damped oscillatory mode (nan: none)."""
    damping_ratio: float
    """Its damping ratio (negative: it grows about this state)."""


@dataclass
class LoopAnalysis:
    """The linearized loop of one scenario at its operating point."""

    scenario: str
    model: str
    controller: str
    operating_time: float
    """s: when the loop is linearized (the reference has stopped)."""
    operating_force: float
    """N: the force that holds the lift at h_e there."""
    poles: np.ndarray
    """rad/s: eigenvalues of the whole closed loop's linearization."""
    decoupled_poles: int
    """How many of ``poles`` belong to states nothing else depends on (an
    integrator whose gain is 0): reported, left out of ``stable``."""
    gain_margin_low: float
    """The loop gain may drop to this factor (< 1) before instability; 0:
    any reduction is tolerated."""
    gain_margin_high: float
    """... and rise to this factor (> 1); inf: any increase."""
    phase_margin: float
    """deg, the smallest over the gain crossovers (nan: none)."""
    crossover_frequency: float
    """rad/s where |L| = 1 for ``phase_margin``."""
    delay_margin: float
    """s: phase margin (rad) / crossover frequency."""
    plant: StateSpace = field(repr=False)
    controller_side: StateSpace = field(repr=False)
    loop_open: bool = False
    """The command does not reach the measurements at the operating point
    (L = 0 at every frequency): a drive's dead band, the hydraulic valve
    centred within its overlap, where a small command passes no flow. The
    loop then has no margins; its poles are those of the plant and the
    controller apart."""
    held_at_rest: bool = False
    """The rest command lies within the drive's dead band (the electric
    drive's brake engaged at a zero command) but the loop is not open:
    the margins at rest are those of the lift the drive holds, not of the
    moving loop (``along_run``)."""
    along_run: list = field(default_factory=list)
    """``FrozenModes`` at the instants of the motion ``modes_along_run``
    keeps, up to the first that grows (empty: not computed): where the
    loop, frozen about the run's state, is least damped. At rest a centred
    valve opens the loop; moving, its flow gain closes it, and a design
    made at h_e can ring lower in the stroke."""
    along_left_out: int = 0
    """Instants of ``ALONG_POINTS`` left out: the command in the drive's
    dead band."""
    along_failure: str = ""
    """Why the run stopped before the motion's end (Drake's integrator
    failed), '' if it did not."""

    @property
    def least_damped(self) -> "FrozenModes | None":
        """The instant of ``along_run`` with the least damped mode (one
        that grows first)."""
        if not self.along_run:
            return None
        return min(self.along_run, key=lambda m: (
            not m.grows, m.damping_ratio if math.isfinite(m.damping_ratio)
            else math.inf))

    @property
    def stable(self) -> bool:
        """No pole in the right half-plane (``stable_poles``)."""
        return stable_poles(self.poles)

    def loop_response(self, omega) -> np.ndarray:
        """L(j w) = -C(j w) P(j w) for each w (complex)."""
        return _loop(self.plant, self.controller_side,
                     np.asarray(omega, float))

    def summary(self) -> dict:
        data = {k: v for k, v in asdict(self).items()
                if k not in ("plant", "controller_side", "poles")}
        data["poles"] = [[float(p.real), float(p.imag)] for p in self.poles]
        data["stable"] = self.stable
        data["oscillations"] = [{"frequency": f, "damping_ratio": zeta}
                                for f, zeta in self.oscillations()]
        data["along_run"] = [_json_numbers(asdict(m))
                             for m in self.along_run]
        return _json_numbers(data)

    def oscillations(self) -> list[tuple[float, float]]:
        """(frequency Hz, damping ratio) of each oscillatory mode (a pole
        pair), slowest first: a hydraulic drive's oil spring shows here."""
        return oscillations(self.poles)

    def to_text(self) -> str:
        poles = ", ".join(f"{p.real:.4g}" if abs(p.imag) < 1e-9 else
                          f"{p.real:.4g}{p.imag:+.4g}j" for p in self.poles)
        lines = [
            f"Linear analysis of {self.scenario} ({self.model}, "
            f"{self.controller}) at rest at h_e, t = "
            f"{self.operating_time:g} s, F = {self.operating_force:.6g} N",
            f"  closed-loop poles (rad/s): {poles}"
            + (f" ({self.decoupled_poles} decoupled)"
               if self.decoupled_poles else ""),
            f"  stable: {'yes' if self.stable else 'NO'}",
        ]
        if self.loop_open:
            lines.append(
                "  the loop is open here: the command does not reach the "
                "measurements at rest (a drive's dead band, such as a "
                "hydraulic valve centred within its overlap, which passes "
                "no flow for a small command), so it has no gain or phase "
                "margin")
        else:
            if self.held_at_rest:
                lines.append(
                    "  the rest command lies within the drive's dead band "
                    "(an electric drive's brake engages there): the "
                    "margins below are those of the lift the drive holds, "
                    "not of the moving loop (along the run)")
            lines.append(
                f"  gain margin: x{self.gain_margin_low:.4g} "
                f"({_db(self.gain_margin_low):.2f} dB) down, x"
                f"{self.gain_margin_high:.4g} "
                f"({_db(self.gain_margin_high):.2f} dB) up")
            lines.append(
                f"  phase margin: {self.phase_margin:.2f} deg at "
                f"{self.crossover_frequency:.4g} rad/s; delay margin "
                f"{self.delay_margin * 1e3:.3f} ms")
        modes = self.oscillations()
        if modes:
            lines.append("  oscillatory modes: " + ", ".join(
                f"{f:.4g} Hz (damping ratio {zeta:.3g})"
                for f, zeta in modes))
        worst = self.least_damped
        if worst is not None:
            where = f"at t = {worst.time:.3g} s, h = {worst.height:.4g} m"
            mode = ("no oscillatory mode" if not math.isfinite(
                worst.frequency) else f"{worst.frequency:.4g} Hz, damping "
                f"ratio {worst.damping_ratio:.3g}")
            left_out = (f", {self.along_left_out} left out: the command "
                        "in the drive's dead band"
                        if self.along_left_out else "")
            lines.append(
                f"  along the run (frozen at {len(self.along_run)} instants "
                f"of the motion{left_out}): least damped {where}: {mode}"
                + (f": the loop grows there ({worst.growth:+.3g} 1/s; "
                   "the motion after it is not analysed)"
                   if worst.grows else ""))
        return "\n".join(lines)

    def warnings(self) -> list[str]:
        """What a designer must see: the loop unstable at rest, or growing
        about some state of its run."""
        out = []
        if not self.stable:
            out.append(f"{self.scenario}: the closed loop is unstable at "
                       "rest at h_e")
        if self.along_failure:
            out.append(f"{self.scenario}: the run stopped before the end of "
                       f"its motion: {self.along_failure}")
        worst = self.least_damped
        if worst is not None and worst.grows:
            mode = (f"a {worst.frequency:.4g} Hz mode of damping ratio "
                    f"{worst.damping_ratio:.3g}"
                    if math.isfinite(worst.damping_ratio)
                    and worst.damping_ratio < 0 else
                    f"a pole at {worst.growth:+.3g} 1/s")
            out.append(
                f"{self.scenario}: the loop frozen about its run's state at "
                f"t = {worst.time:.3g} s (h = {worst.height:.4g} m) has "
                f"{mode}: expect it to ring or drift there (the design "
                "made at h_e does not hold there; docs/guide/analyze.md)")
        return out


def oscillations(poles) -> list[tuple[float, float]]:
    """(frequency Hz, damping ratio) of each oscillatory mode (a pole pair
    of ``poles``), slowest first."""
    pairs = sorted({(abs(p), -p.real / abs(p)) for p in poles
                    if p.imag > 1e-9})
    return [(magnitude / (2 * math.pi), zeta) for magnitude, zeta in pairs]


def _json_numbers(data: dict) -> dict:
    """``data`` with its non-finite floats as None (JSON has no nan)."""
    return {k: (None if isinstance(v, float) and not math.isfinite(v)
                else v) for k, v in data.items()}


def _db(factor: float) -> float:
    if factor == 0:
        return -math.inf
    return 20 * math.log10(factor)


REST_TOLERANCE = 1e-6
"""Drake's Linearize's own equilibrium tolerance on each state derivative
(``equilibrium_check_tolerance``'s default)."""


def _linearize_at_rest(system, context, **ports):
    """Drake's Linearize of ``system`` at ``context``, an operating point
    where every state rests except integrals nothing depends on (the
    hydraulic drive's energy states integrate the pump's power over the
    relief, which flows at rest): a drifting state must have a zero column
    in A, or this is no operating point (a bug: RuntimeError)."""
    linear = Linearize(system, context, equilibrium_check_tolerance=math.inf,
                       **ports)
    rates = system.EvalTimeDerivatives(context).CopyToVector()
    A = np.array(linear.A())
    drifting = np.flatnonzero((np.abs(rates) > REST_TOLERANCE)
                              & np.any(A, axis=0))
    if drifting.size:
        raise RuntimeError(
            f"{system.get_name()}: not at rest at the operating point: "
            f"states {drifting.tolist()} drift at {rates[drifting]} and "
            "others depend on them")
    return linear


def _linearize(system, context) -> StateSpace:
    """From the first (only) input to the first (only) output."""
    linear = _linearize_at_rest(system, context)
    return StateSpace(*(np.array(m) for m in (
        linear.A(), linear.B(), linear.C(), linear.D()))).reduced()


def _check_linearizable(scenario) -> None:
    from lift_drake.models import model_class

    from lift_drake.models import MODELS

    model = model_class(scenario.model)
    if model.linearization_note:
        linearizable = MODELS.names(where=lambda m: not m.linearization_note)
        raise UserError(
            f"model = {scenario.model!r} cannot be linearized by Drake's "
            f"Linearize ({model.linearization_note}): use one of "
            f"{', '.join(linearizable)}")


def _measured(controller) -> tuple:
    """What the controller reads besides its own command: the model's
    actuator state, and the drive's state when it feeds back on it."""
    return ("actuator_state",) + tuple(
        name for name in controller.feedback_inputs if name == "drive_state")


def _sides(scenario):
    """The controller side and the plant side (the drive and the model),
    built apart (see the module docstring) and joined by the measurements
    (``_measured``, stacked), with the systems whose contexts the
    operating point sets."""
    from pydrake.systems.primitives import Demultiplexer, Multiplexer

    from lift_drake.controllers import make_controller
    from lift_drake.drives import make_drive
    from lift_drake.models import make_model

    builder = DiagramBuilder()
    controller = builder.AddSystem(make_controller(scenario))
    if "limited_command" in controller.feedback_inputs:
        builder.Connect(controller.GetOutputPort("control_force"),
                        controller.GetInputPort("limited_command"))
    measured = _measured(controller)
    sizes = [controller.GetInputPort(name).size() for name in measured]
    split = builder.AddSystem(Demultiplexer(sizes))
    for k, name in enumerate(measured):
        builder.Connect(split.get_output_port(k),
                        controller.GetInputPort(name))
    builder.ExportInput(split.get_input_port(), "measurements")
    builder.ExportOutput(controller.GetOutputPort("control_force"),
                         "command")
    controller_side = builder.Build()

    builder = DiagramBuilder()
    model = builder.AddSystem(make_model(scenario))
    drive = builder.AddSystem(make_drive(scenario))
    if drive.uses_actuator_state:
        builder.Connect(model.GetOutputPort("actuator_state"),
                        drive.GetInputPort("actuator_state"))
    builder.Connect(drive.GetOutputPort("control_force"),
                    model.GetInputPort("control_force"))
    builder.ExportInput(drive.GetInputPort("command"), "command")
    join = builder.AddSystem(Multiplexer(sizes))
    sources = {"actuator_state": model.GetOutputPort("actuator_state"),
               "drive_state": drive.GetOutputPort("drive_state")
               if "drive_state" in measured else None}
    for k, name in enumerate(measured):
        builder.Connect(sources[name], join.get_input_port(k))
    builder.ExportOutput(join.get_output_port(), "measurements")
    plant_side = builder.Build()
    return controller_side, controller, plant_side, model, drive


def analyze_loop(scenario, along_run: bool = True) -> LoopAnalysis:
    """The closed loop of ``scenario`` linearized at rest at h_e after its
    reference has stopped (see the module docstring) and, with
    ``along_run``, frozen about its run's state through the motion
    (``modes_along_run``)."""
    from lift_drake.design import equilibrium_force_at_height
    from lift_drake.diagram import build_diagram

    scenario = scenario.replace()
    scenario.validate()
    _check_linearizable(scenario)
    lift = scenario.lift
    h_e = lift.physical.final_height
    force = equilibrium_force_at_height(lift, h_e)
    drive_class = DRIVES.get(scenario.drive.type)
    problem = drive_class.operating_problem(scenario, force)
    if problem:
        raise UserError(problem)
    rest = drive_class.rest_command(scenario, force)

    controller_side, controller, plant_side, model, drive = \
        _sides(scenario)
    motion_end = controller.reference_end(lift)
    t_op = motion_end + 1.0

    plant_context = plant_side.CreateDefaultContext()
    model.SetLiftParameters(plant_context, lift)
    model.SetRestState(plant_context, h_e)
    drive.SetParameters(plant_context, scenario)
    drive.SetRestState(plant_context, scenario, h_e, force)
    plant_side.get_input_port().FixValue(plant_context, [rest])
    y_op = plant_side.get_output_port().Eval(plant_context)
    plant = _linearize(plant_side, plant_context)

    controller_context = controller_side.CreateDefaultContext()
    controller.SetParameters(controller_context, lift, scenario)
    controller_context.SetTime(t_op)
    controller_side.get_input_port().FixValue(controller_context, y_op)
    command = float(controller_side.get_output_port().Eval(
        controller_context)[0])
    if not math.isclose(command, rest, rel_tol=1e-6, abs_tol=1e-9):
        raise UserError(
            f"the {scenario.controller} controller commands {command:.6g} "
            f"at rest at h_e after its motion, not what holds the lift "
            f"there ({rest:.6g}, the {scenario.drive.type} drive's rest "
            "command): the lift does not rest at h_e, so there is no "
            "operating point to linearize about")
    control = _linearize(controller_side, controller_context)

    built = build_diagram(scenario)
    context = built.create_context()
    built.model.SetRestState(context, h_e)
    built.drive.SetRestState(context, scenario, h_e, force)
    context.SetTime(t_op)
    whole = _linearize_at_rest(
        built.diagram, context, input_port_index=InputPortSelection.kNoInput,
        output_port_index=OutputPortSelection.kNoOutput).A()
    poles, decoupled = _seen_poles(whole)

    along, left_out, failure = (
        modes_along_run(scenario, built, motion_end) if along_run
        else ([], 0, ""))

    loop_open = not np.any(_loop(plant, control, FREQUENCIES))
    held = bool(not loop_open
                and abs(rest) <= drive_class.dead_band(scenario))
    low, high = ((math.nan, math.nan) if loop_open
                 else _gain_margins(plant, control))
    margin, crossover = ((math.nan, math.nan) if loop_open
                         else _phase_margin(plant, control))
    return LoopAnalysis(
        scenario=scenario.name, model=scenario.model,
        controller=scenario.controller, operating_time=t_op,
        operating_force=force, poles=poles, decoupled_poles=decoupled,
        gain_margin_low=low, gain_margin_high=high, phase_margin=margin,
        crossover_frequency=crossover,
        delay_margin=(math.radians(margin) / crossover
                      if math.isfinite(margin) and margin > 0 else math.nan),
        plant=plant, controller_side=control, loop_open=loop_open,
        held_at_rest=held,
        along_run=along, along_left_out=left_out, along_failure=failure)


def modes_along_run(scenario, built, reference_end: float,
                    points: int = ALONG_POINTS) -> tuple[list, int, str]:
    """The closed loop ``built`` (``build_diagram(scenario)``) run as
    ``simulate`` runs it and, at ``points`` instants evenly spread over the
    motion (0, ``reference_end``], linearized about its state there by
    Drake's ``Linearize`` with time frozen. Returns:

    * the least damped oscillatory mode and the fastest growth of each
      instant (``FrozenModes``), up to the first that grows (the run rings
      from there, and a ringing run is slow to integrate: 42,945 steps
      instead of 943 below);
    * how many instants were left out because the drive's command lay in
      its dead band (``LiftDrive.dead_band``: the spool within its
      overlap, which the valve controller's command ramps through at a
      slope of overlap / 0.01, 5 for B1_hydraulic against 0.95 outside, a
      gain the loop sees only while passing through; at t = 0.32 s of the
      run for 0.2 below, the only instant that grew, 91 1/s, before it was
      left out);
    * why the run stopped before the motion's end ('' if it did not):
      Drake's integrator failing ends the analysis there, as ``simulate``
      reports it, not with a traceback.

    A frozen linearization of a moving, time-varying loop is a guide, not
    a proof: it shows a mode that grows about the states the run passes
    through. On B1_hydraulic, empty, on the minimal model
    (tests/test_analysis.py): the valve controller designed for a damping
    ratio of 0.1 or 0.2 grows at no instant and its run peaks at 0.51 or
    0.76 m/s^2; for 0.5 it grows at the first (t = 0.32 s: 42 Hz, damping
    ratio -0.10; 13 of the 24, analysed to the end) and its run rings
    (30.5 m/s^2, 42,945 steps).
    """
    from lift_drake.simulation import make_simulator, solver_failure

    context = built.create_context(scenario)
    simulator = make_simulator(built, context, scenario)
    simulator.Initialize()
    band = DRIVES.get(scenario.drive.type).dead_band(scenario)
    drive_context = built.drive.GetMyContextFromRoot(context)
    modes, left_out = [], 0
    for t in np.linspace(0.0, reference_end, points + 1)[1:]:
        try:
            simulator.AdvanceTo(float(t))
        except (RuntimeError, SystemExit) as e:
            # As simulate() reports it: Drake's solvers fail a step so.
            return modes, left_out, solver_failure(context, e)
        if band > 0 and abs(built.drive.GetInputPort("command").Eval(
                drive_context)[0]) <= band:
            left_out += 1
            continue
        A = np.array(Linearize(
            built.diagram, context,
            input_port_index=InputPortSelection.kNoInput,
            output_port_index=OutputPortSelection.kNoOutput,
            equilibrium_check_tolerance=math.inf).A())    # no rest here
        poles, _ = _seen_poles(A)
        frequency, zeta = min(oscillations(poles), key=lambda m: m[1],
                              default=(math.nan, math.nan))
        state = built.model.GetOutputPort("lift_state").Eval(
            built.model.GetMyContextFromRoot(context))
        growth = float(poles.real.max()) if poles.size else -math.inf
        modes.append(FrozenModes(
            time=float(t), height=float(state[LIFT_STATE_NAMES.index("h")]),
            growth=growth, grows=growth > 1.0 / scenario.duration,
            frequency=frequency, damping_ratio=zeta))
        if modes[-1].grows:
            break           # its run rings from here on, slowly to follow
    return modes, left_out, ""


POLE_ROUNDOFF = 1e-9
"""A pole whose real part is within this fraction of the largest pole's
modulus of 0 lies on the imaginary axis to the eigensolver's round-off
(B1_hydraulic at rest with the valve centred has one at +3e-15 or -7e-15
1/s, depending on its gains, beside poles of 1e3 1/s): marginal, not
unstable."""


def stable_poles(poles) -> bool:
    """True if no pole lies right of the imaginary axis by more than the
    round-off ``POLE_ROUNDOFF``."""
    poles = np.asarray(poles, complex)
    if poles.size == 0:
        return True
    bound = POLE_ROUNDOFF * max(1.0, float(np.abs(poles).max()))
    return bool(np.all(poles.real < bound))


def _seen_poles(A) -> tuple[np.ndarray, int]:
    """(sorted eigenvalues of A without its decoupled states, how many of
    them are left out): a state no derivative depends on (a zero column:
    an integrator whose gain is 0) adds a pole at 0 that nothing sees. A
    state that is also constant (a zero row as well: the one a stateless
    law carries in a continuous diagram, ``scalars.symbolic_function``)
    is no dynamics at all and is not counted."""
    kept = np.any(A, axis=0)
    constant = ~kept & ~np.any(A, axis=1)
    poles = np.linalg.eigvals(A[np.ix_(kept, kept)]).astype(complex)
    return np.sort_complex(poles), int(np.sum(~kept & ~constant))


def scaled_loop(plant: StateSpace, control: StateSpace,
                gain: float) -> np.ndarray:
    """The A matrix of the loop closed with ``gain`` x the controller
    (the plant side has no feedthrough: a force moves the lift only
    through its acceleration)."""
    if np.any(plant.D):
        raise ValueError("the plant side has a feedthrough")
    Ap, Bp, Cp = plant.A, plant.B, plant.C
    Ac, Bc, Cc, Dc = control.A, control.B, control.C, control.D
    return np.block([[Ap + gain * Bp @ Dc @ Cp, gain * Bp @ Cc],
                     [Bc @ Cp, Ac]])


def _closed_stable(plant, control, gain) -> bool:
    poles, _ = _seen_poles(scaled_loop(plant, control, gain))
    return stable_poles(poles)


def _loop(plant, control, omega):
    P = plant.response(np.atleast_1d(omega))
    C = control.response(np.atleast_1d(omega))
    return -np.einsum("kij,kjl->k", C, P)


def _refine(function, w0, w1) -> float:
    """The root of ``function`` of log w between w0 and w1."""
    from scipy.optimize import brentq

    return math.exp(brentq(lambda x: function(math.exp(x)),
                           math.log(w0), math.log(w1), xtol=1e-12))


def _gain_margins(plant, control) -> tuple[float, float]:
    """(low, high): see the module docstring."""
    if not _closed_stable(plant, control, 1.0):
        return math.nan, math.nan
    L = _loop(plant, control, FREQUENCIES)
    candidates = []
    # omega = 0: L is real there (unless the loop integrates).
    try:
        L0 = _loop(plant, control, [0.0])[0]
        if np.isfinite(L0) and L0.real < 0:
            candidates.append(-1.0 / L0.real)
    except np.linalg.LinAlgError:
        pass                       # a pole at 0: the loop integrates
    imag = L.imag
    for k in np.nonzero(np.sign(imag[:-1]) * np.sign(imag[1:]) < 0)[0]:
        w = _refine(lambda w: _loop(plant, control, [w])[0].imag,
                    FREQUENCIES[k], FREQUENCIES[k + 1])
        value = _loop(plant, control, [w])[0].real
        if value < 0:
            candidates.append(-1.0 / value)
    low = max([K for K in candidates if K < 1.0], default=0.0)
    high = min([K for K in candidates if K > 1.0], default=math.inf)
    # Confirmed by the eigenvalues of the loop just inside and outside.
    for bound, inside, outside in ((low, 1.0 + 1e-6, 1.0 - 1e-6),
                                   (high, 1.0 - 1e-6, 1.0 + 1e-6)):
        if 0 < bound < math.inf:
            assert _closed_stable(plant, control, bound * inside) and \
                not _closed_stable(plant, control, bound * outside), bound
    return low, high


def _phase_margin(plant, control) -> tuple[float, float]:
    """(smallest phase margin in deg, its crossover in rad/s)."""
    magnitude = np.log(np.abs(_loop(plant, control, FREQUENCIES)))
    best = (math.nan, math.nan)
    for k in np.nonzero(np.sign(magnitude[:-1])
                        * np.sign(magnitude[1:]) < 0)[0]:
        w = _refine(lambda w: math.log(abs(_loop(plant, control,
                                                 [w])[0])),
                    FREQUENCIES[k], FREQUENCIES[k + 1])
        phase = math.degrees(np.angle(_loop(plant, control, [w])[0]))
        margin = (180.0 + phase + 180.0) % 360.0 - 180.0
        if not margin >= best[0]:
            best = (margin, w)
    return best


def bode_figure(analysis: LoopAnalysis, omega=None):
    """The Bode plot of L(j w) with the crossover and the margins marked."""
    import matplotlib.pyplot as plt

    omega = np.logspace(-1, 4, 600) if omega is None else omega
    L = analysis.loop_response(omega)
    figure, (top, bottom) = plt.subplots(2, 1, sharex=True,
                                         figsize=(7, 6))
    if analysis.loop_open:
        top.text(0.5, 0.5, "L = 0: the loop is open at the operating point "
                 "(a dead band)", transform=top.transAxes, ha="center")
    else:
        top.semilogx(omega, 20 * np.log10(np.abs(L)))
    top.axhline(0.0, color="0.5", lw=0.8)
    top.set_ylabel("|L(jω)| (dB)")
    bottom.semilogx(omega, np.degrees(np.unwrap(np.angle(L))))
    bottom.axhline(-180.0, color="0.5", lw=0.8)
    bottom.set_ylabel("arg L(jω) (deg)")
    bottom.set_xlabel("ω (rad/s)")
    if math.isfinite(analysis.crossover_frequency):
        for axis in (top, bottom):
            axis.axvline(analysis.crossover_frequency, color="C3", lw=0.8,
                         ls="--")
    top.set_title(
        f"{analysis.scenario} ({analysis.model}, {analysis.controller}): "
        f"loop transfer at h_e\nphase margin {analysis.phase_margin:.1f}° "
        f"at {analysis.crossover_frequency:.3g} rad/s, gain margin "
        f"x{analysis.gain_margin_low:.3g} down", fontsize=10)
    for axis in (top, bottom):
        axis.grid(True, which="both", alpha=0.3)
    figure.tight_layout()
    return figure


def write_analysis(analysis: LoopAnalysis, folder) -> list:
    """Writes ``<scenario>_loop.json`` and ``<scenario>_bode.png`` into the
    output folder ``folder`` (``lift_drake.outputs``: published together);
    returns their paths."""
    from lift_drake.figures import save_figure
    from lift_drake.outputs import publish

    with publish(folder, "analysis") as staging:
        staging.write_text(f"{analysis.scenario}_loop.json",
                           json.dumps(analysis.summary(), indent=2))
        save_figure(bode_figure(analysis),
                    staging.file(f"{analysis.scenario}_bode.png"))
    return staging.published()
