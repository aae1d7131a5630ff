"""Motion plans, the tracking controller, the actuator model and its
anti-windup."""

import math

import numpy as np
import pytest

from lift_drake.controllers import CONTROLLERS
from lift_drake.drives import drive_config
from lift_drake.drives.servo import ServoConfig, ServoModel
from lift_drake.controllers.anti_windup import AntiWindupIntegrator
from lift_drake.controllers.plans import (SCurveLimits, plan_reference,
                                          s_curve_plan, smoothstep_plan)
from lift_drake.design import final_force, initial_force
from lift_drake.errors import UserError
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate


def sampled(plan, order, n=20001):
    times = np.linspace(plan.start_time(), plan.end_time(), n)
    return np.array([plan.EvalDerivative(t, order)[0, 0] if order
                     else plan.value(t)[0, 0] for t in times])


@pytest.mark.parametrize("h_0, h_e, limits", [
    (0.3, 1.0, SCurveLimits(0.5, 1.0, 5.0)),      # every limit reached
    (0.3, 0.35, SCurveLimits(0.5, 1.0, 5.0)),     # speed not reached
    (0.3, 0.31, SCurveLimits(0.5, 1.0, 5.0)),     # acceleration not either
    (1.0, 0.3, SCurveLimits(0.2, 2.0, 50.0)),     # lowering
])
def test_s_curve_respects_its_limits(h_0, h_e, limits):
    plan = s_curve_plan(h_0, h_e, limits)
    h, v, a, j = (sampled(plan, order) for order in range(4))
    # Piecewise cubic: the limits hold to round-off (1e-9 relative).
    assert np.abs(v).max() <= limits.max_speed * (1 + 1e-9)
    assert np.abs(a).max() <= limits.max_acceleration * (1 + 1e-9)
    assert np.abs(j).max() <= limits.max_jerk * (1 + 1e-9)
    assert h[0] == pytest.approx(h_0, abs=1e-15)
    assert h[-1] == pytest.approx(h_e, abs=1e-12)
    assert abs(v[0]) < 1e-12 and abs(v[-1]) < 1e-12
    assert np.all(np.diff(h) * np.sign(h_e - h_0) >= -1e-15)   # monotonic


def test_the_s_curve_is_time_optimal_when_the_limits_bind():
    """0.7 m at v 0.5, a 1, j 5: ramps of 0.5/1 + 1/5 = 0.7 s each cover
    0.35 m; 0.35 m of cruise at 0.5 m/s: 0.7 s; 2.1 s in all."""
    plan = s_curve_plan(0.3, 1.0, SCurveLimits(0.5, 1.0, 5.0))
    assert plan.end_time() == pytest.approx(2.1, abs=1e-12)
    with pytest.raises(UserError, match="no motion"):
        s_curve_plan(0.5, 0.5, SCurveLimits())


def test_inverse_dynamics_at_rest_is_eq_39(paper):
    """The S-curve starts and ends at rest with zero acceleration, so the
    inverse dynamics there are the statics of eq. (39); the smoothstep
    starts with h'' = 6 (h_e - h_0) / T_a^2, and asks for more."""
    plan = s_curve_plan(0.3, 1.0, SCurveLimits())
    start = plan_reference(paper, plan, 0.0)
    end = plan_reference(paper, plan, plan.end_time())
    assert start[2] == pytest.approx(initial_force(paper), rel=1e-12)
    assert end[2] == pytest.approx(final_force(paper), rel=1e-12)
    # s follows the kinematics of Section 4.1 at the ends, at rest.
    assert start[0] == pytest.approx(paper.s_0)
    assert end[0] == pytest.approx(paper.s_e)
    assert start[1] == 0.0 and abs(end[1]) < 1e-12
    smooth = plan_reference(paper, smoothstep_plan(0.3, 1.0, 2.5), 0.0)
    assert abs(smooth[2]) > abs(initial_force(paper))


@pytest.fixture(scope="module")
def a1_tracking():
    return load_scenario("A1").replace(controller="tracking")


@pytest.mark.parametrize("plan", ["s_curve", "smoothstep"])
def test_tracking_follows_its_plan(a1_tracking, plan):
    """No actuator limit, the minimal model: the inverse dynamics are the
    model's own, so the PD only corrects the integration's error (accuracy
    1e-8): RMS error 1.0e-8 m measured (both plans), bound 1e-4 m (the issue's). The
    smoothstep ends with h'' != 0: after its end the plan must hold the
    platform at rest, or the feedforward keeps an inertial force and the
    lift settles off h_e (0.7 mm, the bug this guards against)."""
    case = a1_tracking.replace()
    case.tracking.plan = plan
    run = simulate(case)
    error = run["s"] - run["reference_position"]
    assert np.sqrt(np.mean(error**2)) < 1e-4
    assert abs(run["h"][-1] - 1.0) < 1e-9
    # It asks for about what the motion needs: near eq. 39's F_0, not the
    # paper's 7.6e5 N.
    assert np.abs(run["control_force"]).max() < 1.2 * abs(
        initial_force(a1_tracking.lift))
    assert (run["h"].max() - 1.0) * 100 < 1e-3      # no overshoot to speak of


def _limited(scenario, back_calculation_time):
    case = scenario.replace(drive=drive_config(
        "servo", max_force=1.12e5, time_constant=0.002))
    case.tracking.integral_gain = 2e6
    case.tracking.back_calculation_time = back_calculation_time
    return simulate(case)


def test_force_limit_and_anti_windup(a1_tracking):
    """|F| <= 1.12e5 N, below the 1.19e5 N the motion needs: the actuator
    saturates, and the integral term winds up unless the back-calculation
    unwinds it (same run, T_t = inf against T_t = 0.05 s). Measured: peak
    command 1.209e5 against 1.148e5 N, 0.46 against 0.265 s saturated,
    overshoot 0.027 against 0.013 %."""
    wound = _limited(a1_tracking, math.inf)
    guarded = _limited(a1_tracking, 0.05)
    for run in (wound, guarded):
        assert np.abs(run["applied_force"]).max() <= 1.12e5 * (1 + 1e-9)

    def saturated_time(run):
        return np.count_nonzero(np.abs(run["control_force"]) > 1.12e5) \
            * run.scenario.output_period

    # The wound-up command asks for more, and for longer.
    assert np.abs(wound["control_force"]).max() > 1.2e5
    assert np.abs(guarded["control_force"]).max() < 1.16e5
    assert saturated_time(guarded) < 0.7 * saturated_time(wound)
    # The wound-up integral overshoots the target further.
    assert wound["h"].max() - 1.0 > 1.5 * (guarded["h"].max() - 1.0)


def test_servo_limits():
    actuator = ServoModel(ServoConfig(max_force=100.0, max_force_rate=1e3,
                                      time_constant=0.1))
    context = actuator.CreateDefaultContext()
    derivative = actuator.AllocateTimeDerivatives()
    for command, force, expected in (
            (50.0, 0.0, 500.0),       # lag: (50 - 0) / 0.1
            (500.0, 0.0, 1000.0),     # saturated at 100, rate-limited
            (-500.0, 0.0, -1000.0),
            (80.0, 90.0, -100.0)):    # lag back
        actuator.get_input_port().FixValue(context, [command])
        context.SetContinuousState([force / 100.0])     # units of F_max
        assert actuator.GetOutputPort("control_force").Eval(context)[0] \
            == pytest.approx(force)
        actuator.CalcTimeDerivatives(context, derivative)
        assert 100.0 * derivative.CopyToVector()[0] == pytest.approx(
            expected)
        assert actuator.GetOutputPort("limited_command").Eval(context)[0] \
            == pytest.approx(max(-100.0, min(100.0, command)))
    assert actuator.ToAutoDiffXd() is not None
    with pytest.raises(UserError, match="drive.servo.max_force = -1"):
        ServoModel(ServoConfig(max_force=-1.0))


def test_anti_windup_integrator():
    integrator = AntiWindupIntegrator(2.0, 0.5)
    context = integrator.CreateDefaultContext()
    derivative = integrator.AllocateTimeDerivatives()
    integrator.GetInputPort("error").FixValue(context, [0.1])
    integrator.GetInputPort("command").FixValue(context, [10.0])
    integrator.GetInputPort("limited_command").FixValue(context, [4.0])
    integrator.CalcTimeDerivatives(context, derivative)
    # xi' = e - (F_limited - F_cmd) / (k_i T_t) = 0.1 + 6 / 1.
    assert derivative.CopyToVector()[0] == pytest.approx(6.1)
    context.SetContinuousState([0.25])
    assert integrator.get_output_port().Eval(context)[0] == -0.5


def test_discrete_servo_and_integrator_step_their_laws():
    """Beside a discrete plant (step h) the servo's force and the
    integrator's state are discrete states: one update is the lag's exact
    solution for the command held over the step, F_0 + (1 - exp(-h/tau))
    (F_cmd - F_0), clamped by the rate limit to h Fdot_max, and the
    integrator's xi + h xi' (exact for the held inputs). Round-off only."""
    h = 1e-3
    actuator = ServoModel(ServoConfig(max_force=100.0, max_force_rate=5e3,
                                      time_constant=0.01), h)
    assert actuator.num_continuous_states() == 0
    from pydrake.systems.analysis import Simulator

    def one_step(system, context):
        """The state after the periodic update at t = 0 (the first)."""
        simulator = Simulator(system, context)
        simulator.AdvanceTo(0.5 * h)
        return context.get_discrete_state_vector().CopyToVector()[0]

    for command, force, expected in (
            (50.0, 0.0, 50.0 * (1 - math.exp(-0.1))),     # the lag
            (500.0, 90.0, 90.0 + 10.0 * (1 - math.exp(-0.1))),  # F_max
            (-500.0, 0.0, -5.0)):             # rate-limited: 9.5 > h 5e3
        context = actuator.CreateDefaultContext()
        actuator.get_input_port().FixValue(context, [command])
        context.SetDiscreteState([force / 100.0])
        assert 100.0 * one_step(actuator, context) == pytest.approx(
            expected, rel=1e-12)
    from lift_drake.scalars import stateless_laws

    with stateless_laws(h):
        integrator = AntiWindupIntegrator(2.0, 0.5)
    assert integrator.num_continuous_states() == 0
    context = integrator.CreateDefaultContext()
    integrator.GetInputPort("error").FixValue(context, [0.1])
    integrator.GetInputPort("command").FixValue(context, [10.0])
    integrator.GetInputPort("limited_command").FixValue(context, [4.0])
    context.SetDiscreteState([0.25])
    assert integrator.get_output_port().Eval(context)[0] == -0.5
    assert one_step(integrator, context) == pytest.approx(0.25 + h * 6.1,
                                                          rel=1e-12)


def test_tracking_on_the_sap_plant_is_a_discrete_diagram():
    """The tracking controller with its servo beside the SAP plant: no
    continuous state, so no integrator runs between the plant's steps and
    the laws are C++ symbolic systems. The run agrees with the minimal
    model's under the continuous controller within the SAP plant's own
    agreement tolerance (its first-order steps at 1 ms; the discrete
    integrator and servo add a delay of half a step)."""
    from lift_drake.diagram import build_diagram
    from lift_drake.models import model_class

    scenario = load_scenario("A1").replace(
        model="plant", controller="tracking", duration=3.0)
    scenario.tracking.integral_gain = 1e6
    built = build_diagram(scenario)
    assert built.diagram.num_continuous_states() == 0
    plant = simulate(scenario, lift_diagram=built)
    minimal = simulate(scenario.replace(model="minimal"))
    assert np.abs(plant["h"] - minimal["h"]).max() < \
        model_class("plant").agreement_tolerance


@pytest.mark.parametrize("name", CONTROLLERS.names())
def test_every_controller_has_the_contract_ports(name):
    """Each controller on A1, with the first registered drive that takes
    its command (the ideal force for the force controllers; the hydraulic
    drive sized for this lift as in B1_hydraulic: the default 80 mm bore
    cannot hold it)."""
    from lift_drake.drives import DRIVES

    kind = CONTROLLERS.get(name).command_kind
    drive = next(d for d in DRIVES.names()
                 if DRIVES.get(d).command_kind == kind)
    config = drive_config(drive)
    config.hydraulic = load_scenario("B1_hydraulic").drive.hydraulic
    scenario = load_scenario("A1").replace(controller=name, drive=config)
    controller = CONTROLLERS.get(name).from_scenario(scenario)
    assert controller.GetInputPort("actuator_state").size() == 2
    assert controller.GetOutputPort("control_force").size() == 1
    for port in controller.logged_outputs:
        assert controller.GetOutputPort(port).size() == 1
    sizes = {"limited_command": 1,
             "drive_state": len(DRIVES.get(drive).state_names)}
    for port in controller.feedback_inputs:
        assert controller.GetInputPort(port).size() == sizes[port]
    run = simulate(scenario.replace(duration=0.2))
    assert np.all(np.isfinite(run["control_force"]))
