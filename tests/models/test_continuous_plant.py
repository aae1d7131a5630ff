"""The SDF in continuous time with exact loop closures."""

import math

import numpy as np
import pytest
from pydrake.symbolic import Variable, cos
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (Linearize,
                                        LogVectorOutput, SymbolicVectorSystem)

from lift_drake.design import design_summary
from lift_drake.models.continuous_plant import (ClosedChain,
                                                ClosedChainSystem,
                                                ClosureError,
                                                ContinuousPlantLiftModel)
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate

# A parallelogram four-bar in the X-Z plane: ground pivots O1 = (0, 0, 0)
# and O2 = (D, 0, 0), two cranks of length L_C and mass M_C, a coupler of
# length D and mass M_K. The coupler only translates, so the linkage moves
# as one pendulum: with theta the cranks' angle from +X toward +Z,
#   (2 M_C L^2 / 3 + M_K L^2) theta'' = -g (M_C L + M_K L) cos(theta).
L_C, D, M_C, M_K, G = 0.5, 0.8, 2.0, 3.0, 9.81
THETA_0 = -math.radians(60)         # 30 degrees from hanging straight down


def four_bar_sdf(pivot_2_x=D) -> str:
    c, s = math.cos(THETA_0), math.sin(THETA_0)
    end = (L_C * c, L_C * s)

    def link(name, mass, length, x, z, pitch):
        i = mass * length**2 / 12
        return f"""
    <link name="{name}"><pose>{x} 0 {z} 0 {pitch} 0</pose>
      <inertial><mass>{mass}</mass><inertia><ixx>{i * 1e-3}</ixx>
        <iyy>{i}</iyy><izz>{i}</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz>
      </inertia></inertial></link>"""

    def revolute(name, parent, child, x_in_child):
        return f"""
    <joint name="{name}" type="revolute"><parent>{parent}</parent>
      <child>{child}</child><pose relative_to="{child}">{x_in_child} 0 0 0 0 0</pose>
      <axis><xyz expressed_in="__model__">0 1 0</xyz>
        <limit><effort>0</effort></limit></axis></joint>"""

    return f"""<?xml version="1.0"?>
<sdf version="1.9" xmlns:drake="http://drake.mit.edu">
  <model name="four_bar">
    <link name="ground"/>
    <joint name="weld" type="fixed"><parent>world</parent><child>ground</child></joint>
    {link("crank_1", M_C, L_C, end[0] / 2, end[1] / 2, -THETA_0)}
    {link("coupler", M_K, D, end[0] + D / 2, end[1], 0)}
    {link("crank_2", M_C, L_C, pivot_2_x + end[0] / 2, end[1] / 2, -THETA_0)}
    {revolute("pivot_1", "ground", "crank_1", -L_C / 2)}
    {revolute("elbow", "crank_1", "coupler", -D / 2)}
    {revolute("pivot_2", "ground", "crank_2", -L_C / 2)}
    <drake:ball_constraint>
      <drake:ball_constraint_body_A>coupler</drake:ball_constraint_body_A>
      <drake:ball_constraint_p_AP>{D / 2} 0 0</drake:ball_constraint_p_AP>
      <drake:ball_constraint_body_B>crank_2</drake:ball_constraint_body_B>
      <drake:ball_constraint_p_BQ>{L_C / 2} 0 0</drake:ball_constraint_p_BQ>
    </drake:ball_constraint>
  </model>
</sdf>
"""


def closed_form_theta(times):
    """The pendulum equation above, integrated by Drake at accuracy 1e-12."""
    theta, theta_dot = Variable("theta"), Variable("theta_dot")
    k = G * (M_C + M_K) * L_C / ((2 * M_C / 3 + M_K) * L_C**2)
    system = SymbolicVectorSystem(state=[theta, theta_dot],
                                  dynamics=[theta_dot, -k * cos(theta)],
                                  output=[theta])
    builder = DiagramBuilder()
    builder.AddSystem(system)
    log = LogVectorOutput(system.get_output_port(), builder, 1e-3)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    context.SetContinuousState([THETA_0, 0.0])
    simulator = Simulator(diagram, context)
    simulator.get_mutable_integrator().set_target_accuracy(1e-12)
    simulator.AdvanceTo(times[-1])
    data = log.FindLog(context)
    return np.interp(times, data.sample_times(), data.data()[0])


def test_four_bar_follows_its_closed_form():
    chain = ClosedChain(four_bar_sdf(), gravity=G)
    assert chain.partition.rank == 2            # 3 rows, 3 q, one DOF
    builder = DiagramBuilder()
    system = builder.AddSystem(ClosedChainSystem(chain))
    log = LogVectorOutput(system.GetOutputPort("state"), builder, 1e-3)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    system.get_input_port().FixValue(
        system.GetMyContextFromRoot(context),
        np.zeros(system.get_input_port().size()))
    simulator = Simulator(diagram, context)
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    simulator.AdvanceTo(2.0)
    data = log.FindLog(context)
    states, times = data.data().T, data.sample_times()
    plant = chain.plant
    plant_context = plant.CreateDefaultContext()
    crank = plant.GetBodyByName("crank_1")
    theta, residual = [], 0.0
    for x in states[::50]:
        plant.SetPositionsAndVelocities(plant_context, x)
        R = plant.EvalBodyPoseInWorld(plant_context, crank).rotation()
        axis = R.matrix()[:, 0]
        theta.append(math.atan2(axis[2], axis[0]))
        residual = max(residual, chain.closure_distances(x[:3]).max())
    expected = closed_form_theta(times[::50])
    assert np.ptp(expected) > 1.0               # a real swing, 60 degrees
    # Both integrated at accuracy 1e-10 or tighter: agreement to 1e-7 rad
    # (the logger samples the state at the steps' ends, after projection).
    assert np.abs(np.array(theta) - expected).max() < 1e-7
    assert residual <= 1e-9


def test_a_closure_that_cannot_close_is_refused():
    with pytest.raises(ClosureError, match=r"ball constraint 1 \(coupler - "
                       r"crank_2\) cannot close: its points are 0.3 m apart"):
        ClosedChain(four_bar_sdf(pivot_2_x=D + 0.3), gravity=G)


@pytest.fixture(scope="module")
def b1_runs():
    b1 = load_scenario("B1")
    return {model: simulate(b1.replace(model=model))
            for model in ("continuous_plant", "minimal", "redundant")}


def test_b1_against_minimal_and_redundant(b1_runs):
    run = b1_runs["continuous_plant"]
    for other, tolerance in (("minimal", 1e-6), ("redundant", 1e-6)):
        # Three error-controlled integrations at accuracy 1e-8: each within
        # 1.1e-7 m of a 1e-12 reference (benchmarks), so within 1e-6 m of
        # one another.
        dh = np.abs(run["h"] - b1_runs[other]["h"]).max()
        assert dh < tolerance
    assert abs(run["h"][-1] - 1.0) < 1e-9            # steady-state error


def test_closures_hold_along_b1(b1_runs):
    """The integrator's states, projected after every step, keep every
    closure to 1e-9 m (measured 1e-12 m); the drift a step corrects is
    its local error (measured 1.6e-11 m)."""
    stats = b1_runs["continuous_plant"].statistics
    assert stats["max_closure_residual"] <= 1e-9
    assert stats["max_step_drift"] < 1e-6
    # The 1 ms samples interpolate the steps (dense output): their gaps
    # are the interpolation's error, of the order of the accuracy.
    assert b1_runs["continuous_plant"].constraint_violation.max() < 1e-6


def test_linearize_through_the_closed_chain(paper):
    """The closed loop (closed chain + the paper's LeafSystem controller)
    linearized by Drake's Linearize at rest at theta_e after T_a, through
    the AutoDiffXd plant: restricted to the closure manifold, its poles are
    the minimal model's closed form (eqs. 69-71)."""
    from lift_drake.controllers.paper import PaperController

    model = ContinuousPlantLiftModel(paper)
    chain = model.chain
    builder = DiagramBuilder()
    system = builder.AddSystem(ClosedChainSystem(chain, statistics=False))
    actuator = builder.AddSystem(model.lift.actuator_state_system())
    controller = builder.AddSystem(PaperController(paper))
    builder.Connect(system.GetOutputPort("state"), actuator.get_input_port())
    builder.Connect(actuator.get_output_port(),
                    controller.GetInputPort("actuator_state"))
    builder.Connect(controller.GetOutputPort("control_force"),
                    system.GetInputPort("actuation"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    context.SetTime(paper.control.actuation_time + 1.0)
    q = model.lift.consistent_positions(paper.physical.final_height)
    q, _, _ = chain.project(q, np.zeros(chain.n_v))
    system.GetMyMutableContextFromRoot(context).SetContinuousState(
        np.concatenate([q, np.zeros(chain.n_v)]))
    # The equilibrium holds to the closures' round-off (accelerations of
    # 1e-9 m/s^2 and below).
    A = Linearize(diagram, context, equilibrium_check_tolerance=1e-6).A()
    part = chain.partition
    J = chain.jacobian(q)
    J_rd = J[np.ix_(part.independent_rows, part.dependent_coordinates)]
    J_ri = J[np.ix_(part.independent_rows, part.independent_coordinates)]
    B = np.zeros((chain.n_q, len(part.independent_coordinates)))
    B[part.dependent_coordinates] = -np.linalg.solve(J_rd, J_ri)
    B[part.independent_coordinates] = np.eye(B.shape[1])
    T = np.block([[B, np.zeros_like(B)], [np.zeros_like(B), B]])
    select = np.concatenate([part.independent_coordinates,
                             chain.n_q + part.independent_coordinates])
    reduced = A[select] @ T            # the dynamics on the manifold
    poles = np.sort_complex(np.linalg.eigvals(reduced).astype(complex))
    expected = design_summary(paper).linearization.poles
    # Independent coordinate: pivot O's angle, theta itself: the same
    # second-order dynamics (round-off of the 18-state linearization).
    np.testing.assert_allclose(poles, expected, rtol=1e-6)
