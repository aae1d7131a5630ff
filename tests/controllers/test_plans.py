"""The plan reference in Drake's C++ (controllers.plans.PlanReference)
against the float plan_reference it implements."""

import numpy as np
import pytest
from pydrake.systems.primitives import Linearize

from lift_drake.controllers.plans import (PlanReference, SCurveLimits,
                                          plan_reference, s_curve_plan,
                                          smoothstep_plan)
from lift_drake.scenario import load_scenario

LOAD = 300.0


def plans_of(lift):
    h_0, h_e = lift.physical.initial_height, lift.physical.final_height
    return {"s_curve": s_curve_plan(h_0, h_e, SCurveLimits(0.1, 0.2, 1.0)),
            "smoothstep": smoothstep_plan(h_0, h_e, 2.5)}


def times_of(plan):
    """Before, along and after the plan, and its breaks exactly (where a
    segment ends and, at the end, where the plan holds still)."""
    return np.concatenate([np.linspace(0.0, plan.end_time() + 1.0, 1001),
                           plan.get_segment_times()])


@pytest.mark.parametrize("scenario", ["B1_hydraulic", "N3_electric"])
@pytest.mark.parametrize("kind", ["s_curve", "smoothstep"])
def test_the_reference_is_plan_reference_to_round_off(scenario, kind):
    """s_ref, s_ref' and F_ff equal the float plan_reference's at every
    time, the breaks and the end included (the smoothstep's h'' jumps to
    0 there), before a hold and after it: the same formula evaluated by
    Drake's C++, so to a few ulps (1e-14 relative; 9.6e-16 measured);
    and so do all the times at once (``PlanReference.batch``: the formula
    on numpy, as a recording takes it)."""
    lift = load_scenario(scenario).lift
    plan = plans_of(lift)[kind]
    system = PlanReference(lift, plan)
    context = system.CreateDefaultContext()
    system.set_plan(context, plan, LOAD)
    port = system.GetOutputPort("plan")
    hold = 0.4 * plan.end_time()

    def compare(times, hold_time):
        batch = system.batch(context, times)
        for t, batched in zip(times, batch):
            context.SetTime(t)
            expected = plan_reference(lift, plan, t, LOAD, hold_time)
            for value in (port.Eval(context), batched):
                np.testing.assert_allclose(
                    value, expected, rtol=1e-14, atol=1e-14 * abs(
                        plan_reference(lift, plan, t, LOAD)[2]),
                    err_msg=f"t = {t}")

    times = times_of(plan)
    compare(times, np.inf)
    system.hold(context, hold)
    compare(times[times >= hold], hold)
    system.hold(context, 2 * hold)             # a later hold changes nothing
    compare(times[times >= hold], hold)
    # A new plan undoes the hold.
    system.set_plan(context, plan, LOAD)
    compare(times, np.inf)


@pytest.mark.parametrize("kind", ["s_curve", "smoothstep"])
def test_a_controller_linearizes_at_every_break_of_its_plan(kind):
    """Drake's derivative of a symbolic condition is NaN where it switches:
    the plan's end and breaks are where the frozen analysis linearizes the
    loop (at the motion's end, ``analysis.modes_along_run``). The speed
    controller (the plan's reference and its law) linearizes there."""
    from lift_drake.controllers import make_controller

    scenario = load_scenario("N3_electric").replace(model="minimal")
    scenario.tracking.plan = kind
    controller = make_controller(scenario)
    context = controller.CreateDefaultContext()
    controller.SetParameters(context, scenario.lift, scenario)
    port = controller.GetInputPort("actuator_state")
    for t in controller._plan.platform.get_segment_times():
        context.SetTime(t)
        port.FixValue(context, [0.5, 0.0])
        linear = Linearize(controller, context,
                           equilibrium_check_tolerance=np.inf)
        assert np.all(np.isfinite(linear.D())), t
