"""A controller for the hydraulic drive: the tracking controller's plans
with a valve command (``command_kind`` 'valve').

Along the platform's plan (``plans``: its actuated coordinate q_ref,
q_ref' and the minimal model's inverse dynamics F_ff), the flow the
cylinder needs, with position and pressure feedback,

    Q = A_A (x_ref' + k_x (x_ref - x)) - k_p (p_A - p_ref),

x = x_0 + sigma (q - q_0) the rod (``drives.hydraulic.rod_geometry``),
p_ref = sigma F_ff / A_A the chamber pressure the motion needs, is
turned into a valve opening through the valve's own flow characteristic
at the present pressure drop (the flow feedforward): raising, a = Q /
(K_v dp / (dp^2 + p_l^2)^(1/4)) with dp = p_s - p_L; lowering a single-
acting lift, a = |Q| / Q_lower (its pressure-compensated flow control);
the spool's overlap is added, u = sign(Q) (o + (1 - o) a) (ramped
through the dead band within 1 % of an opening), clamped to [-1, 1].

The gains come from the drive and lift linearized at h_e
(``drives.hydraulic.operating_point``: the hydraulic resonance omega_h
and the lift's mass at the rod): the pressure feedback is the leakage
coefficient that gives the resonance the damping ratio zeta (Merritt,
*Hydraulic Control Systems*, 1967: zeta_h = (K / 2 A) sqrt(beta m / V)),
k_p = 2 zeta A sqrt(V / (beta m)), and the position loop's gain is a
fraction of the resonance, k_x = ``bandwidth_fraction`` omega_h (the
valve-controlled cylinder's rule k_x < 2 zeta_h omega_h). Each is a
numeric parameter of the context.
"""

import functools
import math
from dataclasses import dataclass

import numpy as np
from pydrake.symbolic import Variable
from pydrake.systems.framework import (BasicVector_, Diagram,
                                       DiagramBuilder, LeafSystem_)
from pydrake.systems.primitives import MatrixGain, Multiplexer

from lift_drake.controllers.plans import PlanReference
from lift_drake.controllers.tracking import (DrivePlanController,
                                          platform_plan)
from lift_drake.errors import UserError
from lift_drake.parameters import check_positive
from lift_drake.scalars import clamp, smax, spow, sqrt, template_system
from lift_drake.traced import write_out

PARAMETERS = ("sigma", "x_0", "q_0", "area", "K_v", "p_lam", "overlap",
              "lowering_flow", "k_x", "k_p", "single")


@dataclass
class ValveTrackingConfig:
    """The valve controller's design (scenario field ``valve_tracking``)."""

    damping_ratio: float = 0.5
    """zeta the pressure feedback gives the hydraulic resonance."""
    bandwidth_fraction: float = 0.25
    """k_x / omega_h: the position loop's gain as a fraction of the
    hydraulic resonance at h_e."""

    def validate(self, prefix: str = "valve_tracking") -> None:
        check_positive(f"{prefix}.damping_ratio", self.damping_ratio)
        check_positive(f"{prefix}.bandwidth_fraction",
                       self.bandwidth_fraction)


def valve_gains(scenario) -> tuple[float, float]:
    """(k_x 1/s, k_p m^3/(s Pa)) of the module docstring at h_e."""
    from lift_drake.drives.hydraulic import operating_point

    config = scenario.valve_tracking
    point = operating_point(scenario, scenario.lift.physical.final_height)
    area = scenario.drive.hydraulic.cylinder.area_a
    k_p = 2 * config.damping_ratio * area * math.sqrt(
        point.chamber_volume / (point.bulk_modulus * point.mass))
    return config.bandwidth_fraction * point.natural_frequency, k_p


def parameter_values(scenario) -> np.ndarray:
    from lift_drake.drives.hydraulic import rod_geometry

    hydraulic = scenario.drive.hydraulic
    sigma, x_0, q_0, _ = rod_geometry(hydraulic, scenario.lift,
                                      scenario.start_height)
    k_x, k_p = valve_gains(scenario)
    valve = hydraulic.valve
    values = dict(
        sigma=sigma, x_0=x_0, q_0=q_0, area=hydraulic.cylinder.area_a,
        K_v=valve.nominal_flow / math.sqrt(valve.nominal_pressure_drop),
        p_lam=valve.laminar_pressure, overlap=valve.overlap,
        lowering_flow=hydraulic.load_holding.lowering_flow, k_x=k_x, k_p=k_p,
        single=1.0 if hydraulic.cylinder.acting == "single" else 0.0)
    return np.array([values[name] for name in PARAMETERS])


FLOW_SMOOTHING = 1e-9
"""m^3/s: the raising and lowering flows are the smooth positive parts
(Q + sqrt(Q^2 + d^2) - d) / 2 of the flow the motion needs: 0 at Q = 0,
within d / 2 = 5e-10 m^3/s of max(Q, 0) (3e-7 of B1_hydraulic's 1.6e-3
m^3/s valve), the raising one less the lowering one exactly Q. The law
then has a derivative at rest (Q = 0), where Drake's symbolic derivative
of a max is NaN and ``Linearize`` of the loop failed (B1_hydraulic at any
payload but 2000 kg, where round-off kept Q off 0)."""


def _positive_part(flow):
    return 0.5 * (flow + sqrt(flow * flow + FLOW_SMOOTHING**2)
                  - FLOW_SMOOTHING)


INPUT_NAMES = ("q_ref", "dq_ref", "F_ff", "q", "dq", "p_s", "p_l", "p_a")
"""The law's inputs: the plan's q_ref, q_ref' and F_ff, the actuated
coordinate q, q', the supply, line and chamber A pressures."""


def valve_command(inputs, P) -> list:
    """[u, Q, x_ref] of the module docstring from ``INPUT_NAMES`` and the
    ``PARAMETERS`` by name, for every scalar type (``lift_drake.scalars``;
    written out for floats, ``ValveLaw``)."""
    q_ref, dq_ref, force, q, _, p_s, p_l, p_a = inputs
    sigma = P["sigma"]
    x_ref = P["x_0"] + sigma * (q_ref - P["q_0"])
    x = P["x_0"] + sigma * (q - P["q_0"])
    p_ref = sigma * force / P["area"]
    flow = (P["area"] * (sigma * dq_ref + P["k_x"] * (x_ref - x))
            - P["k_p"] * (p_a - p_ref))
    drop = smax(p_s - p_l, P["p_lam"])
    per_opening = P["K_v"] * drop / spow(drop * drop + P["p_lam"]**2, 0.25)
    raising = _positive_part(flow) / per_opening
    lowering = _positive_part(-flow) * (
        P["single"] / P["lowering_flow"]
        + (1 - P["single"]) / per_opening)
    opening = raising - lowering
    # The overlap added, continuously: within 1 % of an opening the
    # command ramps through the dead band (sign(a) min(|a| / 0.01, 1)).
    u = clamp(P["overlap"] * clamp(opening / 0.01, -1.0, 1.0)
              + (1 - P["overlap"]) * opening, -1.0, 1.0)
    return [u, flow, x_ref]


def valve_law():
    """(inputs, parameters, outputs) of ``valve_command`` as symbolic
    Variables and Expressions."""
    inputs = [Variable(name) for name in INPUT_NAMES]
    params = [Variable(name) for name in PARAMETERS]
    return inputs, params, valve_command(inputs, dict(zip(PARAMETERS,
                                                           params)))


@functools.cache
def _written_law():
    """``valve_command`` on floats written out (``lift_drake.traced``):
    an evaluation of ``ValveLaw`` costs 23k user-space instructions, one
    of Drake's SymbolicVectorSystem of the same law 107k."""
    return write_out("valve_command", valve_command, [
        ("inputs", len(INPUT_NAMES)), ("P", PARAMETERS)])


@functools.cache
def _array_law():
    """``valve_command`` written out for numpy arrays, a recording's
    samples at once (``ValveTrackingController.batch_outputs``)."""
    return write_out("valve_command", valve_command, [
        ("inputs", len(INPUT_NAMES)), ("P", PARAMETERS)], arrays=True)


@template_system("ValveLaw_")
def ValveLaw_(T):

    class Impl(LeafSystem_[T]):
        """``valve_command``: input ``inputs`` (``INPUT_NAMES``), output
        ``outputs`` [u, Q, x_ref]; numeric parameters ``PARAMETERS``.
        Float, AutoDiffXd and Expression (``Linearize`` of the loop);
        on floats the law written out."""

        def _construct(self, converter=None):
            LeafSystem_[T].__init__(self, converter)
            # Kept: looking a port up costs as much as evaluating it.
            self._inputs = self.DeclareVectorInputPort(
                "inputs", len(INPUT_NAMES))
            self.DeclareNumericParameter(BasicVector_[T](
                len(PARAMETERS)))
            self.DeclareVectorOutputPort(
                "outputs", 3, self._calc,
                {self.all_input_ports_ticket(),
                 self.all_parameters_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, converter=converter)

        def _calc(self, context, output):
            inputs = self._inputs.Eval(context).tolist()
            values = context.get_numeric_parameter(0).CopyToVector().tolist()
            if T is float:
                output.SetFromVector(_written_law()(inputs, values))
                return
            output.SetFromVector(valve_command(
                inputs, dict(zip(PARAMETERS, values))))

    return Impl


ValveLaw = ValveLaw_[None]


class ValveTrackingController(Diagram, DrivePlanController):
    """See the module docstring. Ports: inputs ``actuator_state``,
    ``drive_state`` (the hydraulic drive's); outputs ``control_force``
    (the valve command u), ``flow_command`` (Q, m^3/s),
    ``reference_position`` (x_ref, m), ``feedforward_force``."""

    command_kind = "valve"
    logged_outputs = ("flow_command", "reference_position",
                      "feedforward_force")
    feedback_inputs = ("drive_state",)
    batched_outputs = ("control_force", *logged_outputs)
    law_parameters = staticmethod(parameter_values)

    def __init__(self, scenario):
        Diagram.__init__(self)
        from lift_drake.drives.hydraulic import OUTPUT_NAMES

        lift = scenario.lift
        self._scenario_plan = platform_plan(lift, scenario.tracking)
        builder = DiagramBuilder()
        self._plan = builder.AddNamedSystem(
            "plan", PlanReference(lift, self._scenario_plan))
        self._law = law = builder.AddNamedSystem("valve_law", ValveLaw())
        pressures = builder.AddNamedSystem("pressures", MatrixGain(np.eye(
            len(OUTPUT_NAMES))[[OUTPUT_NAMES.index(n) for n in (
                "supply_pressure", "line_pressure",
                "chamber_a_pressure")]]))
        feed = builder.AddNamedSystem("inputs", Multiplexer([2, 1, 2, 3]))
        builder.Connect(self._plan.GetOutputPort("reference_state"),
                        feed.get_input_port(0))
        builder.Connect(self._plan.GetOutputPort("feedforward_force"),
                        feed.get_input_port(1))
        builder.Connect(pressures.get_output_port(), feed.get_input_port(3))
        builder.Connect(feed.get_output_port(), law.get_input_port())
        for name, row in (("control_force", 0), ("flow_command", 1),
                          ("reference_position", 2)):
            select = builder.AddNamedSystem(f"select_{name}", MatrixGain(
                np.eye(3)[[row]]))
            builder.Connect(law.get_output_port(), select.get_input_port())
            builder.ExportOutput(select.get_output_port(), name)
        builder.ExportOutput(self._plan.GetOutputPort("feedforward_force"),
                             "feedforward_force")
        builder.ExportInput(feed.get_input_port(2), "actuator_state")
        builder.ExportInput(pressures.get_input_port(), "drive_state")
        builder.BuildInto(self)
        self.set_name("valve_tracking_controller")
        self._tracking = scenario.tracking

    def batch_outputs(self, context, times, signals) -> dict:
        """Every output at ``times`` from the recorded actuator and drive
        states there: the plan's (``PlanReference.batch``) and the law's
        written out for arrays (``_array_law``), all samples at once."""
        from lift_drake.drives.hydraulic import OUTPUT_NAMES

        plan = self._plan.batch(context, times)
        pressures = signals["drive_state"][:, [OUTPUT_NAMES.index(n) for n in (
            "supply_pressure", "line_pressure", "chamber_a_pressure")]]
        inputs = np.column_stack([plan, signals["actuator_state"],
                                  pressures]).T
        values = self.law_values(context).tolist()
        with np.errstate(all="ignore"):
            u, flow, x_ref = (np.broadcast_to(v, times.shape)[:, None]
                              for v in _array_law()(inputs, values))
        return {"control_force": u, "flow_command": flow,
                "reference_position": x_ref,
                "feedforward_force": plan[:, 2:3]}

    @classmethod
    def check_scenario(cls, scenario) -> None:
        scenario.tracking.validate()
        scenario.valve_tracking.validate()
        if scenario.drive.type != "hydraulic":
            raise UserError(
                f"controller 'valve_tracking' commands a hydraulic valve: "
                f"drive.type = {scenario.drive.type!r} is invalid, use "
                "hydraulic")
