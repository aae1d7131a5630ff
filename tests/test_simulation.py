"""The recording of a continuous run: signals computed all samples at once
(the model's and the controller's ``batch_outputs``) are what the
diagram's own ports give at those samples."""

import numpy as np
import pytest

from lift_drake.diagram import build_diagram
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate


@pytest.mark.parametrize("name, blocks", [("A1", "primitives"),
                                          ("A1", "leaf_systems"),
                                          ("A1_cylinder", "primitives"),
                                          ("A1_3stages", "primitives")])
def test_batched_samples_are_the_ports_values(name, blocks):
    """With the paper's controller the minimal model's run is recorded
    without a diagram evaluation per sample (``records_state``); at every
    50th sample the diagram's ports, on a context set to that time and
    state, give the recorded values to round-off (1e-12 of each signal's
    largest: the batches run the same laws on numpy)."""
    scenario = load_scenario(name).replace(controller_blocks=blocks,
                                           duration=3.0).validate()
    built = build_diagram(scenario)
    assert built.records_state
    result = simulate(scenario, lift_diagram=built)
    context = built.create_context(scenario)
    theta_reference = built.model.theta_reference
    for k in range(0, len(result.time), 50):
        theta, theta_dot = result.signals["lift_state"][k, :2]
        context.SetTimeAndContinuousState(
            result.time[k], [theta - theta_reference, theta_dot])
        for signal in built.signals:
            value = signal.port.Eval(
                signal.port.get_system().GetMyContextFromRoot(context))
            scale = np.abs(result.signals[signal.name]).max()
            np.testing.assert_allclose(result.signals[signal.name][k], value,
                                       rtol=0, atol=1e-12 * scale,
                                       err_msg=signal.name)


def test_a_controller_with_state_is_recorded_sample_by_sample():
    """The tracking controller's integrator is state the model does not
    hold: its run evaluates the diagram at every sample, as before."""
    scenario = load_scenario("A1").replace(controller="tracking",
                                           duration=1.0).validate()
    built = build_diagram(scenario)
    assert not built.records_state and not built.controller_batched
    assert np.isfinite(simulate(scenario, lift_diagram=built)["h"]).all()
