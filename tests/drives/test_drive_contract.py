"""Every drive keeps the drive contract (``lift_drake.drives``) and runs
with every model as the force drives do: the same lift under the same
drive and controller on each model against the minimal model, within the
model's agreement bound of the force-driven runs (``agreement_tolerance``,
tests/models/test_contract.py)."""

import functools

import numpy as np
import pytest

from lift_drake.controllers import CONTROLLERS
from lift_drake.drives import DRIVES, drive_config, make_drive
from lift_drake.errors import UserError
from lift_drake.models import MODELS
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate

CONTROLLER_OF = {"force": "feedforward_feedback", "servo": "tracking",
                 "hydraulic": "valve_tracking", "electric": "speed_tracking"}
"""A controller for each drive (what its command takes)."""


def scenario_of(drive: str, model: str = "minimal"):
    """B1_hydraulic's lift and plan under ``drive``."""
    scenario = load_scenario("B1_hydraulic").replace(
        model=model, controller=CONTROLLER_OF[drive])
    scenario.drive.type = drive
    # Tighter than the scenario's Radau 3 at 1e-5, so that the models'
    # differences are theirs, not the integrator's, against the 1e-6 m the
    # force-driven models agree to. Hydraulic: Radau 3 at 1e-6 (the
    # continuous and redundant models 3.0e-8 and 1.7e-8 m off the minimal
    # one over 3 s, in 4.5 and 11.9 s; at 1e-7, 3.3e-9 and 3.2e-9 m, but
    # the continuous plant took 6,000 steps a second of Radau 3 and over
    # 5 minutes); electric: Runge-Kutta 5 at 1e-7 (1.2e-10 m off;
    # Radau 3 at 1e-8 takes thousands of steps through its oscillatory
    # screw mode).
    hydraulic = drive == "hydraulic"
    scenario.simulator.integration_scheme = ("radau3" if hydraulic
                                             else "runge_kutta5")
    scenario.simulator.accuracy = 1e-6 if hydraulic else 1e-7
    return scenario.validate()


@pytest.mark.parametrize("name", DRIVES.names())
def test_every_drive_has_the_contract_ports(name):
    scenario = scenario_of(name)
    drive = make_drive(scenario)
    assert drive.GetInputPort("command").size() == 1
    assert drive.GetOutputPort("control_force").size() == 1
    assert drive.GetOutputPort("limited_command").size() == 1
    if drive.uses_actuator_state:
        assert drive.GetInputPort("actuator_state").size() == 2
    if drive.state_names:
        assert drive.GetOutputPort("drive_state").size() == len(
            drive.state_names)
    assert CONTROLLERS.get(CONTROLLER_OF[name]).command_kind == \
        DRIVES.get(name).command_for(scenario)


def test_a_controller_and_a_drive_that_do_not_fit_are_refused():
    scenario = load_scenario("A1")
    with pytest.raises(UserError, match="controller 'feedforward_feedback' "
                       "commands a force .N. but drive 'hydraulic' takes a "
                       "valve opening in .-1, 1.: use controller "
                       "valve_tracking"):
        scenario.replace(drive=drive_config("hydraulic")).validate()


def test_a_fault_the_drive_does_not_model_is_refused():
    """A hose burst needs a hose: on the ideal force drive it is refused
    naming what that drive models and the drive that has it."""
    from lift_drake.drives import Fault

    scenario = load_scenario("A1")
    scenario.faults = [Fault(type="hose_burst", time=1.0)]
    with pytest.raises(UserError, match="faults.0..type = 'hose_burst' is "
                       "invalid for drive 'force', which models only "
                       "emergency_stop: use hydraulic"):
        scenario.validate()


def test_the_force_drive_changes_nothing():
    """The default drive is a pass-through: B1 is the paper's bit for
    bit (the same as wiring the controller to the model)."""
    b1 = load_scenario("B1").replace(duration=0.3)
    run = simulate(b1)
    assert "applied_force" not in run.signals
    np.testing.assert_array_equal(run["control_force"], run.lift_force)


@functools.cache
def minimal_run(drive: str):
    return simulate(scenario_of(drive).replace(duration=3.0))


@pytest.mark.parametrize("drive", ["hydraulic", "electric"])
@pytest.mark.parametrize("model", [m for m in MODELS.names()
                                   if m != "minimal"])
def test_every_model_with_every_drive_agrees_with_the_minimal(model, drive):
    """3 s of B1_hydraulic's raise (the drive's transient and the start
    of the motion) on each model against the minimal model with the same
    drive and controller, as close as the force-driven models agree."""
    reference = minimal_run(drive)
    run = simulate(scenario_of(drive, model).replace(duration=3.0))
    n = min(len(run.time), len(reference.time))
    difference = np.abs(run["h"][:n] - reference["h"][:n]).max()
    assert difference < MODELS.get(model).agreement_tolerance
    assert run["h"][n - 1] - run["h"][0] > 0.05       # it is moving
