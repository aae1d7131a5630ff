"""A controller for the electric drive: the tracking controller's plans
as a motor speed command (``command_kind`` 'speed'; the drive's own speed
loop closes around it).

Along the platform's plan (``plans``: its actuated coordinate q_ref,
q_ref'), the nut's speed the motion needs, with position feedback,

    omega_ref = sigma (q_ref' + k_x (q_ref - q)) / r,

r = lead / (2 pi N) the screw's advance per motor radian and sigma =
``Actuation.extension_sign`` (the rod's extension follows sigma q). The
position gain k_x (1/s) is a numeric parameter of the context; its
default, a tenth of the speed loop's bandwidth k_p K_t / J_e (J_e the
rotor's inertia with the lift's reflected to it at h_e, r^2 I_e /
(dx/dtheta)^2), keeps the cascade's loops apart.
"""

import functools
import typing
from dataclasses import dataclass

import numpy as np
from pydrake.symbolic import Variable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain, Multiplexer

from lift_drake.controllers.plans import PlanReference
from lift_drake.controllers.tracking import (DrivePlanController,
                                          platform_plan)
from lift_drake.errors import UserError
from lift_drake.parameters import check_positive
from lift_drake.scalars import symbolic_function
from lift_drake.traced import write_out_expressions

PARAMETERS = ("sigma", "r", "k_x")


@dataclass
class SpeedTrackingConfig:
    """The speed controller's design (scenario field ``speed_tracking``)."""

    position_gain: typing.Optional[float] = None
    """k_x (1/s); None: ``bandwidth_fraction`` of the speed loop's
    bandwidth at h_e."""
    bandwidth_fraction: float = 0.1
    """k_x over the speed loop's bandwidth at h_e, when ``position_gain``
    is None."""

    def validate(self, prefix: str = "speed_tracking") -> None:
        if self.position_gain is not None:
            check_positive(f"{prefix}.position_gain", self.position_gain)
        check_positive(f"{prefix}.bandwidth_fraction",
                       self.bandwidth_fraction)


def speed_bandwidth(scenario) -> float:
    """1/s: the speed loop's bandwidth k_p K_t / J_e at h_e (the module
    docstring)."""
    from lift_drake.design import equivalent_inertia

    electric, lift = scenario.drive.electric, scenario.lift
    theta = lift.theta_e
    lever = lift.actuator.kinematics(lift, theta)[1]
    reflected = electric.screw_ratio**2 * equivalent_inertia(lift, theta) \
        / lever**2
    return electric.speed_gain * electric.torque_constant / (
        electric.rotor_inertia + reflected)


def position_gain(scenario) -> float:
    """k_x (the module docstring)."""
    config = scenario.speed_tracking
    if config.position_gain is not None:
        return config.position_gain
    return config.bandwidth_fraction * speed_bandwidth(scenario)


def parameter_values(scenario) -> np.ndarray:
    return np.array([scenario.lift.actuator.extension_sign,
                     scenario.drive.electric.screw_ratio,
                     position_gain(scenario)])


def speed_law():
    """(inputs [q_ref, q_ref', q, q'], parameters, outputs [omega_ref])."""
    q_ref, dq_ref, q, dq = (Variable(n) for n in ("q_ref", "dq_ref", "q",
                                                   "dq"))
    params = [Variable(name) for name in PARAMETERS]
    P = dict(zip(PARAMETERS, params))
    omega = P["sigma"] * (dq_ref + P["k_x"] * (q_ref - q)) / P["r"]
    return [q_ref, dq_ref, q, dq], params, [omega]


@functools.cache
def _array_law():
    """``speed_law`` written out for numpy arrays, a recording's samples
    at once (``SpeedTrackingController.batch_outputs``)."""
    inputs, params, outputs = speed_law()
    return write_out_expressions("speed_law", outputs, [*inputs, *params])


class SpeedTrackingController(Diagram, DrivePlanController):
    """See the module docstring. Ports: input ``actuator_state``; outputs
    ``control_force`` (the motor speed command, rad/s) and
    ``reference_position`` (q_ref)."""

    command_kind = "speed"
    logged_outputs = ("reference_position",)
    law_parameters = staticmethod(parameter_values)
    batched_outputs = ("control_force", "reference_position")

    def __init__(self, scenario):
        Diagram.__init__(self)
        lift = scenario.lift
        self._tracking = scenario.tracking
        builder = DiagramBuilder()
        self._plan = builder.AddNamedSystem(
            "plan", PlanReference(lift, platform_plan(lift,
                                                      scenario.tracking)))
        inputs, params, outputs = speed_law()
        self._law = builder.AddNamedSystem(
            "speed_law", symbolic_function(inputs, outputs, params))
        feed = builder.AddNamedSystem("inputs", Multiplexer([2, 2]))
        builder.Connect(self._plan.GetOutputPort("reference_state"),
                        feed.get_input_port(0))
        builder.Connect(feed.get_output_port(), self._law.get_input_port())
        position = builder.AddNamedSystem("reference_position", MatrixGain(
            np.array([[1.0, 0.0]])))
        builder.Connect(self._plan.GetOutputPort("reference_state"),
                        position.get_input_port())
        builder.ExportInput(feed.get_input_port(1), "actuator_state")
        builder.ExportOutput(self._law.get_output_port(), "control_force")
        builder.ExportOutput(position.get_output_port(),
                             "reference_position")
        builder.BuildInto(self)
        self.set_name("speed_tracking_controller")

    def batch_outputs(self, context, times, signals) -> dict:
        """Both outputs at ``times`` from the recorded actuator states
        there: the plan's (``PlanReference.batch``) and the law written
        out for arrays, all samples at once."""
        plan = self._plan.batch(context, times)
        params = self.law_values(context)
        actuator = signals["actuator_state"]
        (omega,) = _array_law()([plan[:, 0], plan[:, 1], actuator[:, 0],
                                 actuator[:, 1], *params])
        return {"control_force": np.broadcast_to(
                    omega, times.shape)[:, None].copy(),
                "reference_position": plan[:, :1].copy()}

    @classmethod
    def check_scenario(cls, scenario) -> None:
        scenario.tracking.validate()
        scenario.speed_tracking.validate()
        if scenario.drive.type != "electric":
            raise UserError(
                "controller 'speed_tracking' commands a motor's speed: "
                f"drive.type = {scenario.drive.type!r} is invalid, use "
                "electric")

