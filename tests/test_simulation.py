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


def test_an_implicit_scheme_is_recorded_from_its_steps():
    """Radau 3, whose dense output Drake 1.51 cannot build, runs B1 on the
    minimal model: its recording is the cubic Hermite interpolation of the
    steps' ends (``StepRecorder``), and at accuracy 1e-6 it stays within
    1e-5 m of a reference at 1e-12 (a relative local error of 1e-6 a step
    on h ~ 1 m over its ~600 steps; measured 4.2e-7 m). A step's end is
    recorded once, at increasing times."""
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

    from lift_drake.simulation import StepRecorder

    b1 = load_scenario("B1").replace(model="minimal", duration=3.0)
    reference = b1.replace()
    reference.simulator.accuracy = 1e-12
    reference.simulator.max_step_size = 2e-3
    implicit = b1.replace()
    implicit.simulator.integration_scheme = "radau3"
    implicit.simulator.accuracy = 1e-6
    result = simulate(implicit)
    assert result.statistics["steps"] > 100
    assert np.abs(result["h"] - simulate(reference)["h"]).max() < 1e-5
    # The recorder keeps each step's end once; its interpolation passes
    # through them with their derivatives.
    built = build_diagram(implicit)
    simulator = Simulator(built.diagram, built.create_context(implicit))
    ApplySimulatorConfig(implicit.simulator, simulator)
    recorder = StepRecorder(built.diagram)
    simulator.set_monitor(recorder)
    simulator.AdvanceTo(0.5)
    assert np.all(np.diff(recorder.times) > 0)
    assert len(recorder.times) == \
        simulator.get_integrator().get_num_steps_taken() + 1
    trajectory = recorder.trajectory()
    np.testing.assert_allclose(trajectory.vector_values(recorder.times),
                               np.array(recorder.states).T, rtol=0,
                               atol=1e-14)
    np.testing.assert_allclose(
        trajectory.EvalDerivative(recorder.times[3]).ravel(),
        recorder.rates[3], rtol=1e-12)


def test_a_step_budget_stops_a_run_at_the_same_step_on_any_machine():
    """``max_step_rate``: a continuous run that takes more integrator steps
    than the budget a simulated second (from the first second on) stops
    with a RunError naming it, at a step that depends on the integrator
    only, not on the wall clock: twice the same stop."""
    from lift_drake.errors import RunError, UserError

    scenario = load_scenario("A1").replace(model="minimal", duration=3.0)
    stops = []
    for _ in range(2):
        with pytest.raises(RunError, match="integrator steps, more than its "
                           "budget of 20 a simulated second") as caught:
            simulate(scenario, max_step_rate=20.0)
        stops.append(caught.value.partial.time[-1])
    assert stops[0] == stops[1] < scenario.duration
    # A generous budget changes nothing.
    free = simulate(scenario)
    budgeted = simulate(scenario, max_step_rate=1e5)
    np.testing.assert_array_equal(free["h"], budgeted["h"])
    with pytest.raises(UserError, match="max_step_rate = 0.0"):
        simulate(scenario, max_step_rate=0.0)


def _plant_run(name, time_step, duration=3.0):
    scenario = load_scenario(name).replace(model="plant", duration=duration)
    scenario.plant.time_step = time_step
    scenario = scenario.validate()
    built = build_diagram(scenario)
    return built, simulate(scenario, lift_diagram=built)


@pytest.mark.parametrize("name, time_step", [("B1", 1.8e-3),
                                              ("N3_roller", 1.7e-3)])
def test_a_plant_logged_at_its_steps_is_sampled_as_at_every_sample(
        name, time_step, monkeypatch):
    """A SAP plant of steps longer than the samples' 1 ms logs its state
    at its steps only; the samples read off them are, to the bit, what a
    logger at every sample records, at the instants a step and a sample
    share too (9 ms: 5 steps of 1.8 ms, which the simulator takes as
    before the 9th sample, 0.009000000000000001 s)."""
    import lift_drake.diagram

    built, result = _plant_run(name, time_step)
    assert built.state_period == time_step
    assert list(built.loggers) == ["model_state"]
    monkeypatch.setattr(lift_drake.diagram, "state_log_period",
                        lambda scenario, only_state: 0.0)
    every, expected = _plant_run(name, time_step)
    assert every.state_period == 0.0
    np.testing.assert_array_equal(result.time, expected.time)
    for signal in built.signals:
        np.testing.assert_array_equal(result.signals[signal.name],
                                      expected.signals[signal.name],
                                      err_msg=signal.name)


def test_a_plants_controller_outputs_are_batched_as_logged(monkeypatch):
    """On the SAP plant the paper controller's outputs are computed after
    the run from the samples' times and actuator states: the values a
    logger of its ports records, to round-off (1e-15 of each signal's
    largest: the same laws on numpy, where the ports run Drake's C++)."""
    from lift_drake.controllers.paper import PaperController

    built, result = _plant_run("B1", 1e-3)
    assert set(built.controller_batched) == {
        "feedforward_force", "feedback_force", "control_force"}
    assert list(built.loggers) == ["model_state"]
    monkeypatch.setattr(PaperController, "batched_outputs", ())
    logged, expected = _plant_run("B1", 1e-3)
    assert not logged.controller_batched
    for name in built.controller_batched:
        scale = np.abs(expected.signals[name]).max()
        np.testing.assert_allclose(result.signals[name],
                                   expected.signals[name], rtol=0,
                                   atol=1e-15 * scale, err_msg=name)


def test_a_continuous_plant_run_is_recorded_from_its_states(monkeypatch):
    """The continuous plant's state is its closed chain's [q; v]: with the
    paper's controller its run is recorded from the dense output's states
    all at once (``records_state``), the same signals to the bit as when
    the diagram is evaluated at every sample."""
    from lift_drake.models.continuous_plant import ContinuousPlantLiftModel

    scenario = load_scenario("B1").replace(model="continuous_plant",
                                           duration=2.0).validate()
    built = build_diagram(scenario)
    assert built.records_state
    result = simulate(scenario, lift_diagram=built)
    monkeypatch.setattr(ContinuousPlantLiftModel, "state_of_continuous",
                        lambda self, x: None)
    every = build_diagram(scenario)
    assert not every.records_state
    expected = simulate(scenario, lift_diagram=every)
    np.testing.assert_array_equal(result.time, expected.time)
    for signal in built.signals:
        np.testing.assert_array_equal(result.signals[signal.name],
                                      expected.signals[signal.name],
                                      err_msg=signal.name)


@pytest.mark.parametrize("name, model, stop", [
    ("B1_hydraulic", "minimal", None),
    ("N3_hydraulic", "continuous_plant", None),
    ("N3_electric", "minimal", 0.8)])
def test_a_drives_run_is_recorded_from_its_states(name, model, stop,
                                                 monkeypatch):
    """With the hydraulic drive and its valve controller, or the electric
    drive and its speed controller, every signal is batched: the drive's
    from its own states (``batch_outputs``; the electric one's from the
    command it received too, held neutral from an emergency stop on), the
    controller's from the plan and the recorded actuator (and drive)
    states, so the run is recorded from the dense output alone. The
    signals equal the diagram's ports evaluated at every sample: the
    model's to the bit, the others to 1e-11 of each column's largest (the
    same laws on numpy: numpy's tanh and pow, and the plan's formula on
    numpy instead of Drake's symbolic tree, differ in the last bits,
    1e-15 relative; the valve's flow is a difference of terms up to 100
    times larger, the screw's force k_s (r theta - x) one of terms 1e3
    times larger: measured 2.5e-13 and 8.9e-13)."""
    from lift_drake.drives import Fault

    scenario = load_scenario(name).replace(model=model, duration=1.5)
    if stop is not None:
        scenario.faults = [Fault(type="emergency_stop", time=stop)]
    scenario = scenario.validate()
    built = build_diagram(scenario)
    assert built.records_state
    assert set(built.drive_batched) == {"drive_state", "applied_force"}
    assert set(built.controller_batched) == {
        "control_force", *built.controller.logged_outputs}
    result = simulate(scenario, lift_diagram=built)
    monkeypatch.setattr(type(built.controller), "batched_outputs", ())
    monkeypatch.setattr(type(built.drive), "batched_outputs", ())
    every = build_diagram(scenario)
    assert not every.records_state and not every.drive_batched
    expected = simulate(scenario, lift_diagram=every)
    np.testing.assert_array_equal(result.time, expected.time)
    for signal in built.signals:
        got, want = result.signals[signal.name], expected.signals[signal.name]
        if signal.name in built.batched:
            np.testing.assert_array_equal(got, want, err_msg=signal.name)
            continue
        for k, column in enumerate(signal.columns):
            np.testing.assert_allclose(
                got[:, k], want[:, k], rtol=0,
                atol=1e-11 * np.abs(want[:, k]).max(), err_msg=column)
