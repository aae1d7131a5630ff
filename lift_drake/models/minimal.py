"""The minimal-coordinate model of Section 4 as a Drake System.

One generalized coordinate, the angle theta of bar OB from the horizontal.
The equation of motion (eqs. 47-59)

    I_e(theta) theta'' = f_b(theta, theta') + f_c(theta, F_c),

is written as ``pydrake.symbolic`` expressions and turned into a
``SymbolicVectorSystem``, so the model runs with float, AutoDiffXd and
Expression scalars and Drake's ``Linearize`` applies to it and to any closed
loop built around it.

Ports of ``MinimalLiftModel`` (a Diagram; the model contract of
``lift_drake.models``)::

    input  ``control_force``   F_c (N), along global +X on roller A;
    output ``lift_state``      [theta, theta', h, h', s, s'], with
                               h = L sin(theta), s = L cos(theta) (Section 4.1);
    output ``actuator_state``  [s, s'] (m, m/s): what the PD feedback measures;
    output ``state``           [theta, theta'] (rad, rad/s), eq. (76).

The load mass m_l is a numeric parameter of the context (the value of the
``load_mass`` source), so a sweep over the payload reuses one diagram.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.symbolic import Expression, Variable, cos, sin, tanh
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (ConstantVectorSource, MatrixGain,
                                        Multiplexer, SymbolicVectorSystem)

from lift_drake.models import LiftModel
from lift_drake.parameters import LiftParameters


def equivalent_inertia(params: LiftParameters, cos_theta, sin_theta,
                       load_mass=None):
    """I_e(theta), eq. (48), for any scalar type (eq. 54 misprints
    2 m_v L^2 for 2 m_r L^2); ``load_mass`` None: the load of Table 2.

    For N stages, I_e = A cos^2 + B sin^2 + C from the bodies' speeds: the
    platform rises at N L cos(theta) theta'; stage k's 4 bars have their
    centres at (L cos/2, (k - 1/2) L sin) and spin at theta'; the bottom
    rollers move at L sin theta', the top ones also rise with the
    platform:

        A = N^2 m_w L^2 + N (4 N^2 - 1) / 3 m_b L^2 + 2 N^2 m_r L^2,
        B = N m_b L^2 + 4 m_r L^2,    C = 4 N I_zz,b,

    which for N = 1 is eq. (48)."""
    L, m_r, m_b = params.L, params.inertia.roller_mass, \
        params.inertia.bar_mass
    N = params.stages
    m_w = params.lumped_masses(load_mass)[0]
    A = (N**2 * m_w + N * (4 * N**2 - 1) / 3 * m_b + 2 * N**2 * m_r) * L**2
    B = (N * m_b + 4 * m_r) * L**2
    return A * cos_theta**2 + B * sin_theta**2 + 4 * N * params.bar_Izz


def lift_state_of(params: LiftParameters, theta, theta_dot, cos=np.cos,
                  sin=np.sin) -> list:
    """[theta, theta', h, h', s, s'] with h = N L sin(theta), s =
    L cos(theta) (Section 4.1, N stages), for any scalar type given its cos
    and sin."""
    L, H = params.L, params.top_height
    return [theta, theta_dot, H * sin(theta), H * cos(theta) * theta_dot,
            L * cos(theta), -L * sin(theta) * theta_dot]


@dataclass
class MinimalModelExpressions:
    """Symbolic terms of eqs. (34), (47)-(59) in the variables below."""

    theta: Variable
    theta_dot: Variable
    control_force: Variable
    inertia: Expression
    """I_e(theta), eq. (48)."""
    uncontrolled_force: Expression
    """f_b(theta, theta'), eq. (59)."""
    controlled_force: Expression
    """f_c = -F_c L sin(theta), eq. (59)."""
    kinetic_energy: Expression
    """T = I_e theta'^2 / 2, eq. (47)."""
    potential_energy: Expression
    """U = m_e g L sin(theta), eq. (34) (the constant m_l g V dropped)."""

    @property
    def acceleration(self) -> Expression:
        """theta'' = (f_b + f_c) / I_e, eqs. (55), (58), (77)."""
        return (self.uncontrolled_force + self.controlled_force) / self.inertia


def minimal_model_expressions(params: LiftParameters, theta=None,
                              load_mass=None) -> MinimalModelExpressions:
    """Builds the symbolic terms of the minimal model for ``params``.

    ``theta``: the angle as a Variable or an expression (default a new
    Variable 'theta'); ``load_mass``: m_l as a number or a symbolic
    expression (default Table 2's load)."""
    params.validate()
    theta = Variable("theta") if theta is None else theta
    theta_dot = Variable("theta_dot")
    F_c = Variable("F_c")
    L, g = params.L, params.g
    _, m_e, m_v = params.lumped_masses(load_mass)
    inertia = equivalent_inertia(params, cos(theta), sin(theta),
                                 load_mass)                           # (48)
    f_b = (-m_v * L**2 * sin(2 * theta) * theta_dot**2
           - m_e * g * L * cos(theta)
           - params.sigma_e * L**2 * sin(theta) ** 2 * theta_dot)    # (59)
    friction = params.friction
    if friction.coulomb > 0:
        # The 4 guides slide at s' = -L sin(theta) theta' (the top rollers
        # relative to the platform as the bottom ones on the ground), each
        # against -F_C tanh(s' / eps) along X; in theta: times ds/dtheta.
        s_dot = -L * sin(theta) * theta_dot
        f_b = f_b + 4 * friction.coulomb * L * sin(theta) * tanh(
            s_dot / friction.regularization)
    # f_c = F dq/dtheta: -F_c L sin(theta) for the roller, eq. (59).
    actuator_rate = params.actuator.kinematics(params, theta, cos, sin)[1]
    f_c = F_c * actuator_rate                                        # (59)
    return MinimalModelExpressions(
        theta=theta, theta_dot=theta_dot, control_force=F_c,
        inertia=inertia, uncontrolled_force=f_b, controlled_force=f_c,
        kinetic_energy=0.5 * inertia * theta_dot**2,
        potential_energy=m_e * g * L * sin(theta))


class MinimalLiftModel(Diagram, LiftModel):
    """The minimal-coordinate model of Section 4 (see the module docstring).

    The continuous state is [theta - theta_0, theta'] (eq. 76 shifted by
    Table 3's theta_0), so the default context is the rest state at h_0;
    the ``state`` output gives [theta, theta'].
    """

    label = "minimal model"
    max_stages = None
    actuator_types = ("roller", "cylinder")

    @classmethod
    def check_scenario(cls, scenario) -> None:
        load = scenario.lift.load
        if not load.is_centred:
            from lift_drake.errors import UserError

            raise UserError(
                f"lift.load = ({load.offset_x:g}, {load.offset_y:g}) m is "
                "invalid for model 'minimal', which is planar and symmetric: "
                "the load must be centred (0, 0); an eccentric load needs "
                "plant, continuous_plant or redundant")
    linearization_note = ""
    marker = "^"
    expected_cost = 0.01

    def __init__(self, params: LiftParameters):
        Diagram.__init__(self)
        self.params = params
        self.theta_reference = params.theta_0
        offset = Variable("theta_offset")
        load_mass = Variable("load_mass")
        terms = minimal_model_expressions(
            params, theta=self.theta_reference + offset, load_mass=load_mass)
        theta = terms.theta
        lift_state = lift_state_of(params, theta, terms.theta_dot, cos, sin)
        q, dq = params.actuator.kinematics(params, theta, cos, sin)
        dynamics = SymbolicVectorSystem(
            state=[offset, terms.theta_dot],
            input=[terms.control_force, load_mass],
            dynamics=[terms.theta_dot, terms.acceleration],
            output=lift_state + [q, dq * terms.theta_dot])

        builder = DiagramBuilder()
        builder.AddNamedSystem("minimal_dynamics", dynamics)
        inputs = builder.AddNamedSystem("inputs", Multiplexer([1, 1]))
        self._load_mass = builder.AddNamedSystem(
            "load_mass", ConstantVectorSource([params.inertia.load_mass]))
        builder.Connect(self._load_mass.get_output_port(),
                        inputs.get_input_port(1))
        builder.Connect(inputs.get_output_port(), dynamics.get_input_port())
        # Outputs: lift_state (6), then the actuated coordinate q and q'
        # (the roller's s, s'; a cylinder's length and its rate).
        select_state = builder.AddNamedSystem(
            "select_state", MatrixGain(np.eye(8)[0:2, :]))
        select_lift = builder.AddNamedSystem(
            "select_lift_state", MatrixGain(np.eye(8)[0:6, :]))
        select_actuator = builder.AddNamedSystem(
            "select_actuator", MatrixGain(np.eye(8)[6:8, :]))
        for select in (select_state, select_lift, select_actuator):
            builder.Connect(dynamics.get_output_port(),
                            select.get_input_port())
        builder.ExportInput(inputs.get_input_port(0), "control_force")
        builder.ExportOutput(select_lift.get_output_port(), "lift_state")
        builder.ExportOutput(select_actuator.get_output_port(),
                             "actuator_state")
        builder.ExportOutput(select_state.get_output_port(), "state")
        builder.BuildInto(self)
        self.set_name("minimal_model")
        self._dynamics = dynamics

    @classmethod
    def from_scenario(cls, scenario, meshcat=None) -> "MinimalLiftModel":
        return cls(scenario.lift)

    batched_outputs = ("lift_state", "actuator_state", "state")

    def batch_outputs(self, states: np.ndarray) -> dict:
        """The outputs from rows [theta, theta'] by the functions the
        SymbolicVectorSystem's outputs are written with, on numpy."""
        theta, theta_dot = states[:, 0], states[:, 1]
        params = self.params
        lift_state = np.column_stack(lift_state_of(
            params, theta, theta_dot, np.cos, np.sin))
        return {"lift_state": lift_state,
                "actuator_state": params.actuator_state(theta, theta_dot),
                "state": states[:, :2].copy()}

    def state_of_continuous(self, x: np.ndarray) -> np.ndarray:
        """[theta_0 + offset, theta']: the state is kept as the offset from
        theta_0 (its reference)."""
        return np.column_stack([self.theta_reference + x[:, 0], x[:, 1]])

    def SetAngle(self, context, theta, theta_dot=0.0) -> None:
        """Sets the state to bar angle ``theta`` and rate ``theta_dot``
        (any scalar type of the context)."""
        self._dynamics.GetMyMutableContextFromRoot(context) \
            .SetContinuousState([theta - self.theta_reference, theta_dot])

    def SetRestState(self, context, height: float) -> None:
        self.SetAngle(context, self.params.theta_of_height(height, "height"))

    def RestAccelerations(self, context) -> np.ndarray:
        own = self._dynamics.GetMyMutableContextFromRoot(context)
        x = own.get_continuous_state_vector().CopyToVector()
        own.SetContinuousState([x[0], 0.0])
        return self._dynamics.EvalTimeDerivatives(own).CopyToVector()[1:]

    def SetLiftParameters(self, context, lift: LiftParameters) -> None:
        self._load_mass.get_mutable_source_value(
            self._load_mass.GetMyMutableContextFromRoot(context)
        ).SetFromVector([lift.inertia.load_mass])
