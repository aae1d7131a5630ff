"""lift-drake tune against the issue's example and an infeasible
specification.

The example's values are re-run at the scenario's accuracy (Table 7) on
the minimal model and on the SAP plant (1 ms), and every one must lie
within its limit: no tolerance is added to a limit."""


import pytest

from lift_drake.cli import main
from lift_drake.errors import UserError
from lift_drake.scenario import load_scenario
from lift_drake.tuning import (LIMITS, Design, TuningSpec, design_scenario,
                               evaluate, load_spec, plan_limits, tune)


@pytest.fixture(scope="module")
def example():
    spec, folder = load_spec("raise_2000kg")
    return tune(spec, folder)


def test_example_is_met_on_minimal_and_plant(example):
    assert example.feasible and example.verified
    assert set(example.checked) == {"minimal", "plant"}
    for model, evaluations in example.checked.items():
        assert [e.payload for e in evaluations] == [0.0, 2000.0]
        for e in evaluations:
            assert not e.failure
            for name in LIMITS:
                assert e.values[name] <= getattr(example.spec, name), (
                    model, e.payload, name)


def test_the_paper_start_misses_the_example(example):
    """The tuner starts at the paper's pole placement (5 Hz, xi = 2) with
    the plan at half the acceleration limit: that plan does not end within
    3 s, so the specification is met by the tuning, not by the start."""
    from lift_drake.simulation import simulate

    spec = example.spec
    start = Design(5.0, 2.0, 1.0, 0.5)
    run = evaluate(spec, design_scenario(spec, load_scenario("A1"), start,
                                         2000.0), simulate)
    assert run.margins["motion_time"] < 0
    assert run.smallest[0] == "motion_time"


def test_tuned_scenario_runs(example, tmp_path):
    from lift_drake.tuning import write_tuning

    paths = write_tuning(example, tmp_path)
    scenario = load_scenario(paths[0])
    assert scenario.controller == "tracking"
    assert scenario.drive.type == "servo"
    assert scenario.drive.servo.max_force == example.spec.max_force
    assert scenario.lift.inertia.load_mass == 2000.0
    assert scenario.tracking.integral_gain == pytest.approx(
        example.gains["k_i"])
    assert example.linear["phase_margin"] > 0


def test_infeasible_specification_is_reported(tmp_path, capsys):
    status = main(["tune", "too_fast", "--out", str(tmp_path)])
    assert status == 1
    text = capsys.readouterr().out
    assert "CANNOT meet the specification; binding limit: motion_time" in text
    assert (tmp_path / "too_fast_tuned.yaml").is_file()


def test_force_below_holding_is_infeasible_without_running():
    result = tune(TuningSpec(name="weak", max_force=1e5))
    assert not result.feasible and result.simulations == 0
    assert result.binding.startswith("max_force: 109338 N (eq. 39)")


def test_plan_fits_the_motion_time():
    spec = TuningSpec(max_acceleration=0.6)
    limits = plan_limits(spec, load_scenario("A1"), 0.8)
    from lift_drake.controllers.plans import s_curve_plan

    duration = s_curve_plan(0.3, 1.0, limits).end_time()
    # Aimed at the motion time less 1e-6 of it, to brentq's 1e-12 m/s.
    assert spec.motion_time * (1 - 2e-6) < duration < spec.motion_time
    assert limits.max_acceleration == pytest.approx(0.48)


@pytest.mark.parametrize("changes, match", [
    ({"payload_range": [2000.0, 0.0]}, "payload_range = \\[2000.0, 0.0\\]"),
    ({"max_force": -1.0}, "max_force = -1.0"),
    ({"max_evaluations": 2}, "max_evaluations = 2"),
    ({"verify_model": "nope"}, "nope"),
])
def test_bad_specifications(changes, match):
    with pytest.raises(UserError, match=match):
        TuningSpec(**changes).validate()


def test_unknown_spec_name():
    with pytest.raises(UserError, match="unknown specification 'nope': the "
                       "shipped ones are raise_2000kg, too_fast"):
        load_spec("nope")


def test_a_check_model_that_cannot_take_the_lift_is_refused_first(
        monkeypatch):
    # Every shipped model builds a cylinder: one is made to declare it
    # cannot, and the tuner must refuse before any run.
    from lift_drake.models.plant import PlantLiftModel

    monkeypatch.setattr(PlantLiftModel, "actuator_types", ("roller",))
    with pytest.raises(UserError, match="'cylinder' is invalid for model "
                       "'plant'"):
        tune(TuningSpec(base="A1_cylinder", verify_model="plant"))


def test_a_base_on_a_hydraulic_drive_is_refused_not_replaced():
    """The tuner puts a servo of the spec's force limit in the drive's
    place: a base on a hydraulic drive is refused in one line before any
    run, rather than tuned as another machine."""
    with pytest.raises(UserError, match="base = 'B1_hydraulic' has drive "
                       "'hydraulic': tune designs the tracking controller "
                       "on a force drive"):
        tune(TuningSpec(base="B1_hydraulic"))
