"""The minimal-coordinate model of Section 4 as a Drake System.

One generalized coordinate, the angle theta of bar OB from the horizontal.
The equation of motion (eqs. 47-59)

    I_e(theta) theta'' = f_b(theta, theta') + f_c(theta, F_c),

is written as ``pydrake.symbolic`` expressions and turned into a
``SymbolicVectorSystem``, so the model runs with float, AutoDiffXd and
Expression scalars and Drake's ``Linearize`` applies to it and to any closed
loop built around it.

Ports of ``MinimalLiftModel`` (a Diagram):
    input  ``control_force``  F_c (N), along global +X on roller A;
    output ``state``          [theta, theta'] (rad, rad/s), eq. (76);
    output ``lift_state``     [theta, theta', h, h', s, s'], with
                              h = L sin(theta), s = L cos(theta) (Section 4.1);
    output ``roller_state``   [s, s'] (m, m/s): what the PD feedback measures.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.symbolic import Expression, Variable, cos, sin
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, SymbolicVectorSystem

from lift_drake.parameters import LiftParameters

LIFT_STATE_NAMES = ("theta", "theta_dot", "h", "h_dot", "s", "s_dot")
"""Order of the entries of every model's ``lift_state`` output."""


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


def minimal_model_expressions(params: LiftParameters) -> MinimalModelExpressions:
    """Builds the symbolic terms of the minimal model for ``params``."""
    params.validate()
    theta, theta_dot = Variable("theta"), Variable("theta_dot")
    F_c = Variable("F_c")
    L, g = params.L, params.g
    m_b, m_r = params.inertia.bar_mass, params.inertia.roller_mass
    inertia = (params.m_w * L**2 * cos(theta) ** 2 + m_b * L**2
               + 4 * params.bar_Izz + 2 * m_r * L**2 * sin(theta) ** 2
               + 2 * m_r * L**2)                                     # (48)
    f_b = (-params.m_v * L**2 * sin(2 * theta) * theta_dot**2
           - params.m_e * g * L * cos(theta)
           - params.sigma_e * L**2 * sin(theta) ** 2 * theta_dot)    # (59)
    f_c = -F_c * L * sin(theta)                                      # (59)
    return MinimalModelExpressions(
        theta=theta, theta_dot=theta_dot, control_force=F_c,
        inertia=inertia, uncontrolled_force=f_b, controlled_force=f_c,
        kinetic_energy=0.5 * inertia * theta_dot**2,
        potential_energy=params.m_e * g * L * sin(theta))


def MinimalLiftModel(params: LiftParameters):
    """The minimal-coordinate model of Section 4 (see the module docstring).

    Returns a Diagram named ``minimal_model`` whose continuous state is
    [theta, theta'] (eq. 76). Its default state is zero: the caller sets the
    initial condition, e.g. [theta_0, 0] of eq. (79), with
    ``context.SetContinuousState``.
    """
    terms = minimal_model_expressions(params)
    theta, theta_dot = terms.theta, terms.theta_dot
    L = params.L
    lift_state = [theta, theta_dot,
                  L * sin(theta), L * cos(theta) * theta_dot,
                  L * cos(theta), -L * sin(theta) * theta_dot]
    dynamics = SymbolicVectorSystem(
        state=[theta, theta_dot], input=[terms.control_force],
        dynamics=[theta_dot, terms.acceleration], output=lift_state)
    dynamics.set_name("minimal_dynamics")

    builder = DiagramBuilder()
    builder.AddSystem(dynamics)
    select_state = builder.AddNamedSystem(
        "select_state", MatrixGain(np.eye(6)[0:2, :]))
    select_roller = builder.AddNamedSystem(
        "select_roller", MatrixGain(np.eye(6)[4:6, :]))
    builder.Connect(dynamics.get_output_port(), select_state.get_input_port())
    builder.Connect(dynamics.get_output_port(),
                    select_roller.get_input_port())
    builder.ExportInput(dynamics.get_input_port(), "control_force")
    builder.ExportOutput(select_state.get_output_port(), "state")
    builder.ExportOutput(dynamics.get_output_port(), "lift_state")
    builder.ExportOutput(select_roller.get_output_port(), "roller_state")
    diagram = builder.Build()
    diagram.set_name("minimal_model")
    return diagram



def lift_states_from_states(params: LiftParameters, states) -> np.ndarray:
    """The ``lift_state`` output for many states at once: rows [theta,
    theta'] -> rows [theta, theta', h, h', s, s'] (numpy, vectorized)."""
    theta, theta_dot = np.asarray(states, float).T
    L = params.L
    return np.column_stack([theta, theta_dot, L * np.sin(theta),
                            L * np.cos(theta) * theta_dot,
                            L * np.cos(theta), -L * np.sin(theta) * theta_dot])
