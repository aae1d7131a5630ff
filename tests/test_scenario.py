import pytest

from lift_drake.design import feedback_gains
from lift_drake.errors import UserError
from lift_drake.io import ConfigError
from lift_drake.parameters import LiftParameterError
from lift_drake.scenario import (AGREEMENT_TESTS, PAPER_CASES, Scenario,
                                 load_scenario, named_scenarios)


def test_paper_cases_ship_with_table10_values():
    assert set(PAPER_CASES + AGREEMENT_TESTS) <= set(named_scenarios())
    expected = {  # Table 10: T_a, k_c, sigma_c (printed digits)
        "A1": (2.5, 1.308e6, 1.610e5), "A2": (5.0, 1.308e6, 1.610e5),
        "A3": (7.5, 1.308e6, 1.610e5), "B1": (2.5, 1.308e6, 1.610e5),
        "B2": (2.5, 6.541e5, 8.049e4), "B3": (2.5, 3.924e6, 6.439e5)}
    for case, (T_a, k_c, sigma_c) in expected.items():
        scenario = load_scenario(case)
        assert scenario.name == case
        assert scenario.model == ("minimal" if case[0] == "A" else "plant")
        assert scenario.lift.control.actuation_time == T_a
        gains = feedback_gains(scenario.lift)
        assert gains[0] == pytest.approx(k_c, rel=5e-4)
        assert gains[1] == pytest.approx(sigma_c, rel=5e-4)
        assert scenario.duration == 10.0 and scenario.output_period == 1e-3


def test_start_heights():
    assert load_scenario("dynamic").start_height == 0.3
    assert load_scenario("static").start_height == 1.0


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ConfigError, match=r"unknown scenario 'B7'.*B1"):
        load_scenario("B7")


@pytest.mark.parametrize("text, error, match", [
    ("model: simscape\n", LiftParameterError, "model = 'simscape'"),
    ("controller: bang_bang\n", LiftParameterError, "controller"),
    ("duration: -1\n", LiftParameterError, "duration = -1"),
    ("initial_height: 1.5\n", LiftParameterError, "initial_height = 1.5"),
    ("lift: {physical: {final_height: 0}}\n", LiftParameterError,
     "final_height = 0"),
    ("model: plant\nplant: {time_step: 0}\n", LiftParameterError,
     "time_step = 0"),
    ("durration: 3\n", ConfigError, "durration"),
    ("duration: [3\n", ConfigError, "bad.yaml"),
])
def test_bad_scenario_yaml(tmp_path, text, error, match):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(error, match=match) as info:
        load_scenario(path)
    assert "\n" not in str(info.value)


def test_yaml_scenario_with_drake_configs(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text(
        "model: plant\nduration: 2.0\n"
        "plant: {time_step: 0.0005, discrete_contact_approximation: sap}\n"
        "simulator: {integration_scheme: runge_kutta5, accuracy: 1.0e-9}\n"
        "visualization: {publish_period: 0.05}\n"
        "lift: {inertia: {load_mass: 500}}\n")
    scenario = load_scenario(path)
    assert scenario.name == "mine"
    assert scenario.plant.time_step == 0.0005
    assert scenario.simulator.integration_scheme == "runge_kutta5"
    assert scenario.visualization.publish_period == 0.05
    assert scenario.lift.inertia.load_mass == 500


def test_default_scenario_is_valid():
    assert Scenario().validate().model == "minimal"


def test_a_scenario_can_name_a_mechanism_file(tmp_path):
    """The shipped mechanism file, named by a scenario (relative to the
    scenario's folder), gives the redundant model the same run as the
    lift's parameters (the file is that lift's data); a model built from
    the parameters refuses it."""
    import shutil

    import numpy as np

    from lift_drake.paths import PAPER_MECHANISM_YAML
    from lift_drake.simulation import simulate

    shutil.copy(PAPER_MECHANISM_YAML, tmp_path / "lift.yaml")
    (tmp_path / "run.yaml").write_text(
        "model: redundant\nmechanism: lift.yaml\nduration: 0.2\n")
    scenario = load_scenario(tmp_path / "run.yaml")
    assert scenario.mechanism == str((tmp_path / "lift.yaml").resolve())
    from_file = simulate(scenario)
    from_parameters = simulate(scenario.replace(mechanism=None))
    np.testing.assert_allclose(from_file["h"], from_parameters["h"],
                               rtol=0, atol=1e-12)
    with pytest.raises(LiftParameterError, match="cannot be used with "
                       "model 'plant'"):
        scenario.replace(model="plant").validate()
    with pytest.raises(UserError, match="is not where this "
                       "mechanism is posed"):
        simulate(scenario.replace(initial_height=0.5))


def test_actuator_too_weak_to_hold_is_warned():
    from lift_drake.drives import drive_config

    weak = load_scenario("A1").replace(drive=drive_config("servo",
                                                          max_force=1e5))
    assert any("below the force that holds the lift at h = 0.3 m" in note
               for note in weak.warnings())
    strong = weak.replace(drive=drive_config("servo", max_force=2.5e5))
    assert not any("holds the lift" in note for note in strong.warnings())
