"""The electric drive: a servo motor, a gearbox and a ball screw pushing
the actuated coordinate, with a holding brake; the motor's speed loop
(or its current) commanded.

The laws (``pydrake.symbolic``, evaluated in C++ by a
``SymbolicVectorSystem``, so ``Linearize`` runs through them), the
standard servo-drive model (e.g. Simscape Electrical's DC motor and
Simscape's Leadscrew block; H. Gross, J. Hamann, G. Wiegaertner,
*Electrical Feed Drives in Automation*, Siemens/Publicis 2001):

* **Motor**: torque tau = K_t i, back-EMF K_e omega; the current follows
  its reference i_ref within the current limit |i| <= I_max and the
  voltage limit |R i + K_e omega| <= V_max (a current loop much faster
  than the mechanics: with an inductance L > 0 as a first-order lag of
  time constant L / R); rotor inertia J, viscous drag b.
* **Command**: ``speed`` (rad/s of the motor; a PI speed loop, i_ref =
  k_p (omega_ref - omega) + k_i xi, xi' = omega_ref - omega + (i_sat -
  i_ref) / k_p, its integral unwound by back-calculation while the current
  saturates, tracking time k_p / k_i) or ``current`` (A).
* **Gearbox and screw**: the nut advances r = lead / (2 pi N) per motor
  radian; the screw's axial stiffness k_s and damping c_s couple the nut
  to the rod: F = k_s (r theta - x) + c_s (r omega - x'), x = x_0 + sigma
  (q - q_0) the rod's extension along the actuated coordinate q (sigma =
  ``Actuation.extension_sign``). The screw's friction is load-dependent,
  |F| r mu tanh(omega / omega_eps), mu = 1/eta_f - 1 while the motor
  drives the load and 1 - eta_b while the load drives the motor, so the
  torque the screw takes is F r / eta_f raising and F r eta_b when
  back-driven (the forward and back-driving efficiencies).
* **Brake**: engaged, it holds the rotor at the angle where it engaged
  by a stiff torsional spring and damper (its lining's compliance, k_b and
  a critical damping), up to its torque T_b, beyond which it slips (its
  anchor then moves with the rotor); released, its anchor follows the
  rotor. 'auto' engages it while the command is zero (within
  ``brake_band``), 'engaged' and 'released' always.

Default values: a 5 kW servo motor (K_t = K_e = 1.5 N m/A, 40 A, 560 V,
1 ohm, 1e-2 kg m^2 with its gearbox and screw: an electromechanical time
constant J R / K_t^2 of 4.4 ms), a 1:20 gearbox and a 20 mm lead screw of
90 % forward and 80 % back-driving efficiency and 5e8 N/m axial
stiffness; a designer sets their own (``lift-drake statics`` says the
torque and speed the lift needs).
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.symbolic import (Expression, Variable, abs as sabs,
                              if_then_else, max as smax, min as smin, tanh)
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (MatrixGain, Multiplexer,
                                        SymbolicVectorSystem)

from lift_drake.drives import LiftDrive
from lift_drake.errors import UserError, check_choice
from lift_drake.parameters import check_nonnegative, check_positive
from lift_drake.traced import write_out_expressions

COMMANDS = ("speed", "current")
BRAKES = ("auto", "released", "engaged")


@dataclass
class ElectricConfig:
    """The electric drive (``drive: {type: electric, electric: {...}}``;
    the module docstring gives the equations)."""

    command: str = "speed"
    """'speed': the motor's speed (rad/s) through the drive's speed loop;
    'current': the motor current (A)."""
    torque_constant: float = 1.5
    """K_t (N m/A), also the back-EMF constant K_e (V s/rad)."""
    max_current: float = 40.0
    """I_max (A)."""
    max_voltage: float = 560.0
    """V_max (V) of the inverter's DC link."""
    resistance: float = 1.0
    """R (ohm) of the winding (phase to phase)."""
    inductance: float = 0.0
    """L (H); 0: the current follows its reference at once."""
    rotor_inertia: float = 1e-2
    """J (kg m^2): the motor's rotor with the gearbox and the screw
    reflected to its shaft."""
    viscous_drag: float = 1e-3
    """b (N m s/rad) on the motor's shaft."""
    gear_ratio: float = 20.0
    """N: motor turns per screw turn."""
    lead: float = 0.02
    """m the nut advances per screw turn."""
    forward_efficiency: float = 0.9
    """eta_f: the screw's, the motor driving the load."""
    back_efficiency: float = 0.8
    """eta_b: the screw's, the load driving the motor."""
    screw_stiffness: float = 5e8
    """k_s (N/m): the screw's and nut's axial stiffness."""
    screw_damping: float = 2e6
    """c_s (N s/m): the drive train's damping of the screw's axial mode
    with the lift's mass (its damping ratio c_s / (2 sqrt(k_s m)) is 0.2 to
    1.2 over the paper's lift, 44,000 to 1,300 kg at the rod)."""
    friction_regularization: float = 1.0
    """omega_eps (rad/s of the motor, whose range is hundreds) of the
    screw's friction."""
    speed_gain: float = 2.0
    """k_p (A s/rad) of the speed loop."""
    speed_integral_gain: float = 40.0
    """k_i (A/rad) of the speed loop."""
    brake: str = "auto"
    """'auto' (engaged while the command is zero), 'released',
    'engaged'."""
    brake_torque: float = 60.0
    """T_b (N m on the motor's shaft)."""
    brake_stiffness: float = 2e3
    """k_b (N m/rad): the engaged brake's torsional stiffness (a few mrad
    under the load's torque: 1 um at the rod)."""
    brake_band: float = 1e-3
    """|command| below which 'auto' engages the brake (rad/s or A)."""

    def validate(self, prefix: str = "drive.electric") -> "ElectricConfig":
        check_choice(f"{prefix}.command", self.command, COMMANDS)
        check_choice(f"{prefix}.brake", self.brake, BRAKES)
        for name in ("torque_constant", "max_current", "max_voltage",
                     "resistance", "rotor_inertia", "gear_ratio", "lead",
                     "screw_stiffness", "friction_regularization",
                     "brake_stiffness", "brake_band"):
            check_positive(f"{prefix}.{name}", getattr(self, name))
        for name in ("inductance", "viscous_drag", "screw_damping",
                     "speed_gain", "speed_integral_gain", "brake_torque"):
            check_nonnegative(f"{prefix}.{name}", getattr(self, name))
        for name in ("forward_efficiency", "back_efficiency"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 < value <= 1):
                raise UserError(f"{prefix}.{name} = {value!r} is invalid: "
                                "must lie in (0, 1]")
        return self

    @property
    def screw_ratio(self) -> float:
        """r (m per motor radian) = lead / (2 pi N)."""
        return self.lead / (2 * math.pi * self.gear_ratio)

    def stall_force(self) -> float:
        """N: the largest force the motor raises a load with, eta_f K_t
        I_max / r."""
        return (self.forward_efficiency * self.torque_constant
                * self.max_current / self.screw_ratio)


CONFIG = ElectricConfig
"""The settings of the drive (``drives.DriveConfig``'s field
``electric``)."""
STRUCTURE = ("command", "brake")
"""The settings that shape the drive's equations."""
PARAMETERS = ("sigma", "x_0", "q_0", "K_t", "I_max", "V_max", "R", "L",
              "J", "b", "r", "mu_f", "mu_b", "k_s", "c_s", "omega_eps",
              "k_p", "k_i", "T_brake", "k_brake", "c_brake", "brake_band")
STATE_NAMES = ("motor_angle", "motor_speed", "current", "speed_integral",
               "brake_anchor")
OUTPUT_NAMES = ("motor_speed", "current", "motor_torque", "screw_force",
                "rod_extension", "nut_extension", "brake_engaged",
                "voltage")


def parameter_values(config: ElectricConfig, scenario) -> np.ndarray:
    lift = scenario.lift
    q_0 = lift.actuator_position(lift.theta_of_height(
        scenario.start_height))
    values = dict(
        sigma=lift.actuator.extension_sign, x_0=0.0, q_0=q_0,
        K_t=config.torque_constant, I_max=config.max_current,
        V_max=config.max_voltage, R=config.resistance, L=config.inductance,
        J=config.rotor_inertia, b=config.viscous_drag, r=config.screw_ratio,
        mu_f=1 / config.forward_efficiency - 1,
        mu_b=1 - config.back_efficiency, k_s=config.screw_stiffness,
        c_s=config.screw_damping, omega_eps=config.friction_regularization,
        k_p=config.speed_gain, k_i=config.speed_integral_gain,
        T_brake=config.brake_torque, k_brake=config.brake_stiffness,
        c_brake=2 * math.sqrt(config.brake_stiffness * config.rotor_inertia),
        brake_band=config.brake_band)
    return np.array([values[name] for name in PARAMETERS])


def electric_dynamics(structure: dict):
    """(state, input, derivatives, outputs) of the drive for ``structure``
    (command kind, brake mode, an inductance or not), and the parameters'
    variables; input = [command, q, q']."""
    state = [Variable(name) for name in STATE_NAMES]
    theta, omega, current, xi, anchor = state
    u, q, q_dot = Variable("u"), Variable("q"), Variable("q_dot")
    params = [Variable(name) for name in PARAMETERS]
    P = dict(zip(PARAMETERS, params))
    x = P["x_0"] + P["sigma"] * (q - P["q_0"])
    x_dot = P["sigma"] * q_dot
    r = P["r"]
    screw = P["k_s"] * (r * theta - x) + P["c_s"] * (r * omega - x_dot)

    # The current the inverter can drive: its limit and the voltage's.
    back_emf = P["K_t"] * omega
    high = smin(P["I_max"], (P["V_max"] - back_emf) / P["R"])
    low = smax(-P["I_max"], (-P["V_max"] - back_emf) / P["R"])
    if structure["command"] == "speed":
        error = u - omega
        wanted = P["k_p"] * error + P["k_i"] * xi
    else:
        error = Expression(0.0)
        wanted = u
    reference = smin(smax(wanted, low), high)
    if structure["inductance"]:
        i = current
        current_rate = (reference - current) * P["R"] / P["L"]
    else:
        i = reference
        current_rate = Expression(0.0)
    # The speed loop's integral unwinds by back-calculation while the
    # current saturates (tracking time T_i = k_p / k_i, Astrom and
    # Hagglund's choice for a PI): continuous in the state, where holding
    # it (a switch on saturation) makes the integrator chatter on the
    # current limit's boundary.
    xi_rate = (error + (reference - wanted) / P["k_p"]) if \
        structure["command"] == "speed" else Expression(0.0)

    torque = P["K_t"] * i
    # The screw's load-dependent friction: mu_f while the motor drives
    # (the screw's force and the nut's motion agree), mu_b when the load
    # drives the motor.
    driving = 0.5 * (1 + tanh(screw * omega * r
                              / (1.0 + sabs(screw) * P["omega_eps"] * r)))
    mu = P["mu_f"] * driving + P["mu_b"] * (1 - driving)
    friction = sabs(screw) * r * mu * tanh(omega / P["omega_eps"])
    brake_mode = structure["brake"]
    if brake_mode == "auto":
        engaged = if_then_else(sabs(u) < P["brake_band"], 1.0, 0.0)
    else:
        engaged = Expression(1.0 if brake_mode == "engaged" else 0.0)
    spring = P["k_brake"] * (theta - anchor) + P["c_brake"] * omega
    slipping = if_then_else(sabs(spring) > P["T_brake"], 1.0, 0.0)
    brake = engaged * smin(smax(spring, -P["T_brake"]), P["T_brake"])
    omega_rate = (torque - screw * r - friction - P["b"] * omega
                  - brake) / P["J"]
    anchor_rate = (1 - engaged * (1 - slipping)) * omega
    derivatives = [omega, omega_rate, current_rate, xi_rate, anchor_rate]
    voltage = P["R"] * i + back_emf
    outputs = [P["sigma"] * screw, u, omega, i, torque, screw, x, r * theta,
               engaged, voltage]
    return state, [u, q, q_dot], params, derivatives, outputs


_ARRAY_OUTPUTS = {}
"""structure -> the drive's outputs written out for arrays."""


class ElectricDrive(Diagram, LiftDrive):
    """The electric drive of the module docstring. Ports: inputs
    ``command`` (rad/s of the motor, or A), ``actuator_state``; outputs
    ``control_force``, ``limited_command``, ``drive_state``
    (``OUTPUT_NAMES``)."""

    label = "electric"
    command_kind = "speed"
    """The default (``ElectricConfig.command``; ``command_for`` says the
    scenario's)."""
    state_names = OUTPUT_NAMES
    headline = ("current", "motor current (A)", 1.0)
    # N3, 14 s: 142 s on the redundant model (B1 with the force: 4.5 s
    # for 10 s).
    cost_factor = 22.0

    def __init__(self, config: ElectricConfig, scenario):
        Diagram.__init__(self)
        self.config = config.validate()
        structure = {"command": config.command, "brake": config.brake,
                     "inductance": config.inductance > 0}
        state, inputs, params, derivatives, outputs = electric_dynamics(
            structure)
        laws = SymbolicVectorSystem(state=state, input=inputs,
                                    parameter=params, dynamics=derivatives,
                                    output=outputs)
        # The outputs on numpy, for a recording's samples at once
        # (batch_outputs), written once for each structure in a process.
        key = tuple(sorted(structure.items()))
        if key not in _ARRAY_OUTPUTS:
            _ARRAY_OUTPUTS[key] = write_out_expressions(
                "electric_outputs", outputs, [*state, *inputs, *params])
        self._array_outputs = _ARRAY_OUTPUTS[key]
        builder = DiagramBuilder()
        builder.AddNamedSystem("electric", laws)
        feed = builder.AddNamedSystem("inputs", Multiplexer([1, 2]))
        builder.Connect(feed.get_output_port(), laws.get_input_port())
        size = len(outputs)
        for name, rows in (("control_force", [0]), ("limited_command", [1]),
                           ("drive_state", list(range(2, size)))):
            select = builder.AddNamedSystem(f"select_{name}", MatrixGain(
                np.eye(size)[rows]))
            builder.Connect(laws.get_output_port(), select.get_input_port())
            builder.ExportOutput(select.get_output_port(), name)
        builder.ExportInput(feed.get_input_port(0), "command")
        builder.ExportInput(feed.get_input_port(1), "actuator_state")
        builder.BuildInto(self)
        self.set_name("electric_drive")
        self._laws = laws

    batched_outputs = ("control_force", "limited_command", "drive_state")
    batch_reads_command = True

    def batch_outputs(self, context, states, actuator_state,
                      command=None) -> dict:
        """Every output at a continuous run's samples, all at once: the
        laws' output expressions written out for numpy
        (``traced.write_out_expressions``) at the drive's states (N, 5),
        its ``command`` (N,) and the ``actuator_state`` (N, 2) there."""
        params = self._laws.GetMyContextFromRoot(context) \
            .get_numeric_parameter(0).CopyToVector()
        n = len(states)
        with np.errstate(all="ignore"):
            values = self._array_outputs([
                *np.asarray(states, float).T, np.asarray(command, float),
                *np.asarray(actuator_state, float).T, *params])
        columns = [np.broadcast_to(np.asarray(v, float), (n,))
                   for v in values]
        return {"control_force": columns[0][:, None].copy(),
                "limited_command": columns[1][:, None].copy(),
                "drive_state": np.column_stack(columns[2:])}

    @classmethod
    def from_scenario(cls, scenario, time_step: float = 0.0):
        return cls(scenario.drive.electric, scenario)

    @classmethod
    def command_for(cls, scenario) -> str:
        return scenario.drive.electric.command

    def SetParameters(self, context, scenario) -> None:
        self._laws.GetMyMutableContextFromRoot(context) \
            .get_mutable_numeric_parameter(0).SetFromVector(
                parameter_values(scenario.drive.electric, scenario))

    def SetRestState(self, context, scenario, height: float,
                     force: float) -> None:
        """At rest, the screw holding ``force``: the nut ahead of the rod
        by its compression F / k_s, the motor still; an engaged brake (at
        a zero command) carries the screw's torque F r on its spring
        (current command); with a speed command the speed loop's integral
        holds the current F r / K_t and the brake carries nothing, as a
        servo drive pre-torques its motor before it releases the brake (so
        the load does not drop onto the motor at the release)."""
        config = scenario.drive.electric
        lift = scenario.lift
        sigma = lift.actuator.extension_sign
        values = dict(zip(PARAMETERS, parameter_values(config, scenario)))
        q = lift.actuator_position(lift.theta_of_height(height))
        x = values["x_0"] + sigma * (q - values["q_0"])
        screw = sigma * force
        state = np.zeros(len(STATE_NAMES))
        state[0] = (x + screw / config.screw_stiffness) / config.screw_ratio
        torque = screw * config.screw_ratio
        state[4] = state[0] + torque / config.brake_stiffness
        if config.command == "speed":
            current = torque / config.torque_constant
            state[3] = current / config.speed_integral_gain
            state[4] = state[0]
        self._laws.GetMyMutableContextFromRoot(context) \
            .SetContinuousState(state)

    @classmethod
    def dead_band(cls, scenario) -> float:
        """The 'auto' brake's band: a command within it engages the brake,
        which holds the motor (the frozen analysis leaves those instants
        out; at rest, ``analysis.LoopAnalysis.held_at_rest``)."""
        config = scenario.drive.electric
        return config.brake_band if config.brake == "auto" else 0.0

    @classmethod
    def check_scenario(cls, scenario) -> None:
        """The load within the motor's stall force (raising at its current
        limit) over the travel."""
        from lift_drake.design import peak_holding_force

        config = scenario.drive.electric.validate()
        lift = scenario.lift
        force, where = peak_holding_force(lift, scenario.start_height,
                                          lift.physical.final_height)
        stall = config.stall_force()
        if force > stall:
            current = force * config.screw_ratio / (
                config.forward_efficiency * config.torque_constant)
            raise UserError(
                f"drive.electric: the motor raises at most {stall:.4g} N "
                f"(its stall force eta_f K_t I_max / r), below the "
                f"{force:.4g} N that holds {lift.inertia.load_mass:g} kg at"
                f" h = {where:.3g} m: max_current >= {current:.4g} A (or a "
                "finer screw, a larger gear_ratio) holds it")

    @classmethod
    def sizing(cls, scenario, height: float, force: float) -> dict:
        """The motor's torque that raises ``force`` (|F| r / eta_f) and its
        speed at the plan's speed there (|dx/dh| v / r)."""
        from lift_drake.drives import planned_speed, travel_lever

        config = scenario.drive.electric
        r = config.screw_ratio
        return {"motor_torque": (abs(force) * r / config.forward_efficiency,
                                 "N m"),
                "motor_speed": (travel_lever(scenario, height)
                                * planned_speed(scenario) / r, "rad/s")}

    @classmethod
    def force_axis(cls, scenario):
        config = scenario.drive.electric
        return ("motor torque raising it (N m)",
                1e3 * config.screw_ratio / config.forward_efficiency)

    @classmethod
    def warnings(cls, scenario, holding: float, where: float) -> list:
        from lift_drake.drives import planned_speed, travel_lever

        config = scenario.drive.electric
        lift = scenario.lift
        heights = np.linspace(scenario.start_height,
                              lift.physical.final_height, 41)
        levers = [travel_lever(scenario, h) for h in heights]
        k = int(np.argmax(levers))
        top = config.max_voltage / config.torque_constant   # no load
        reach = top * config.screw_ratio / levers[k]
        if reach >= planned_speed(scenario):
            return []
        return [f"drive.electric: the motor's no-load speed {top:.4g} "
                f"rad/s raises the platform at {reach:.3g} m/s at most (at "
                f"h = {heights[k]:.3g} m), below the plan's "
                f"{planned_speed(scenario):g} m/s: the motion will lag its "
                "plan"]

    @classmethod
    def fastest_rate(cls, scenario) -> float:
        """The screw's axial mode with the rotor's inertia reflected to
        the rod, sqrt(k_s r^2 / J) (rad/s), or the current's lag."""
        config = scenario.drive.electric
        rates = [math.sqrt(config.screw_stiffness * config.screw_ratio**2
                           / config.rotor_inertia),
                 math.sqrt(config.brake_stiffness / config.rotor_inertia)]
        if config.inductance > 0:
            rates.append(config.resistance / config.inductance)
        if config.command == "speed":
            rates.append(config.speed_gain * config.torque_constant
                         / config.rotor_inertia)
        return max(rates)
