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
    """The shipped too_fast, on 5 candidates (the fewest allowed) instead
    of its 30: no design moves 0.7 m in 1 s within 0.6 m/s^2 (2.2 s at
    least), so the motion time binds from the first candidate on."""
    from lift_drake.paths import SCENARIO_DIR

    text = (SCENARIO_DIR / "specs" / "too_fast.yaml").read_text()
    assert "max_evaluations: 30" in text
    spec = tmp_path / "too_fast.yaml"
    spec.write_text(text.replace("max_evaluations: 30", "max_evaluations: 5"))
    status = main(["tune", str(spec), "--out", str(tmp_path / "out")])
    assert status == 1
    text = capsys.readouterr().out
    assert "CANNOT meet the specification; binding limit: motion_time" in text
    assert (tmp_path / "out" / "too_fast_tuned.yaml").is_file()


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
                       "shipped ones are raise_2000kg, raise_electric, "
                       "raise_hydraulic, too_fast"):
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


@pytest.mark.parametrize("changes, match", [
    ({"base": "B1_hydraulic", "nominal_payload": 1000.0},
     "nominal_payload = 1000.0 is invalid for base = 'B1_hydraulic'"),
    ({"base": "B1_hydraulic", "max_pressure": 2.5e7},
     "max_pressure = 25000000.0 Pa is invalid for base = 'B1_hydraulic': "
     "its supply gives at most 2e\\+07 Pa"),
    ({"base": "A1", "max_flow": 1e-3},
     "max_flow = 0.001 is invalid for base = 'A1' \\(drive 'force'\\): it "
     "bounds the hydraulic drive"),
    ({"base": "B1_hydraulic", "max_pressure": -1.0}, "max_pressure = -1.0"),
    ({"base": "A1", "max_current": 30.0},
     "max_current = 30.0 is invalid for base = 'A1' \\(drive 'force'\\): it "
     "bounds the electric drive; a force drive is bounded by max_force"),
    ({"base": "N3_electric", "max_flow": 1e-3},
     "max_flow = 0.001 is invalid for base = 'N3_electric' \\(drive "
     "'electric'\\): it bounds the hydraulic drive$"),
    ({"base": "N3_electric", "max_current": 50.0},
     "max_current = 50.0 A is invalid for base = 'N3_electric': its drive "
     "gives at most 40 A"),
    ({"base": "N3_electric", "nominal_payload": 500.0},
     "nominal_payload = 500.0 is invalid for base = 'N3_electric' \\(drive "
     "'electric'\\): the speed_tracking controller has no force "
     "feedforward"),
    ({"base": "N3_electric", "max_motor_speed": 0.0},
     "max_motor_speed = 0.0"),
])
def test_limits_that_do_not_fit_the_drive_are_refused(changes, match):
    with pytest.raises(UserError, match=match):
        tune(TuningSpec(**changes))


@pytest.mark.parametrize("limit, binding, through", [
    ({"base": "B1_hydraulic", "max_pressure": 1e7}, "max_pressure: 1.15",
     "over the bore's area"),
    ({"base": "N3_electric", "max_current": 25.0}, "max_current: 30.89",
     "through the screw and the motor")])
def test_a_drive_limit_below_holding_is_infeasible_without_running(
        limit, binding, through):
    """B1_hydraulic holds the lift at h_0 with 2000 kg at 11.5 MPa (eq. 39
    over the 110 mm bore): a 10 MPa limit cannot be met. N3_electric
    raises 2000 kg from h_0 against 2.62e5 N (eq. 39) with F r / (eta_f
    K_t) = 30.9 A (r = 0.02 m / (2 pi 20)): a 25 A limit cannot be met.
    No run is spent to say so."""
    result = tune(TuningSpec(**limit))
    assert not result.feasible and result.simulations == 0
    assert result.binding.startswith(binding)
    assert through in result.binding


@pytest.fixture(scope="module")
def hydraulic():
    spec, folder = load_spec("raise_hydraulic")
    return spec, folder, load_scenario(spec.base, folder)


def test_the_default_valve_design_rings_at_no_payload(hydraulic):
    """The valve controller's default zeta_h = 0.5 on raise_hydraulic's
    base (B1_hydraulic, which ships 0.1): at 0 kg that feedback rings
    against the 35 Hz spool, and the candidate's run is cut at the step
    budget (it takes more than CANDIDATE_STEP_RATE steps a simulated
    second) and fails. A softer feedback (zeta_h = 0.1) raises the empty
    lift within every limit of the specification."""
    from lift_drake.simulation import simulate
    from lift_drake.tuning import (CANDIDATE_STEP_RATE, VALVE_LIMITS,
                                   ValveDesign, _hydraulic_limits, _quick)

    spec, _, base = hydraulic
    spec = _hydraulic_limits(spec, base)
    assert (spec.max_pressure, spec.max_flow) == (2e7, 1.6e-3)
    runs = {}
    for zeta in (0.5, 0.1):
        scenario = design_scenario(
            spec, base, ValveDesign(zeta, 0.15, 0.5), 0.0, "minimal")
        runs[zeta] = evaluate(spec, _quick(scenario), simulate,
                              max_step_rate=CANDIDATE_STEP_RATE)
    assert "integrator steps" in runs[0.5].failure
    assert runs[0.5].smallest[1] == -1e3
    good = runs[0.1]
    assert not good.failure and set(good.values) == set(VALVE_LIMITS)
    assert good.smallest[1] > 0, good.margins


def test_a_hydraulic_base_keeps_its_drive_and_tunes_its_valve_controller(
        hydraulic, tmp_path):
    """A short tuning (5 candidates, the heaviest payload only, checked on
    the minimal model): the winner is the best candidate, the checks
    re-run it at the scenario's accuracy within the pressure and flow
    limits, and the tuned scenario keeps the hydraulic drive with the
    valve controller's tuned values."""
    from dataclasses import replace

    from lift_drake.tuning import VALVE_LIMITS, ValveDesign, write_tuning

    spec, folder, _ = hydraulic
    spec = replace(spec, payload_range=[2000.0, 2000.0], max_evaluations=5,
                   verify_model="minimal")
    result = tune(spec, folder)
    assert isinstance(result.design, ValveDesign)
    assert result.feasible and result.verified, result.to_text()
    # The candidates are minimal-model runs (the base's own model, the SAP
    # plant, only checks the winner): the winner's tuning run is one. Its
    # design is read back from the tuner's cache key (12 digits), so the
    # steps of Radau 3 at 1e-5 fall elsewhere and the sampled peaks move
    # by up to 5e-4 relative; the SAP plant's check of raise_hydraulic's
    # winner at 2000 kg is 17 % off the minimal model's in the peak
    # acceleration (0.348 against 0.299 m/s^2) and 2.3 % in the peak flow.
    from lift_drake.simulation import simulate
    from lift_drake.tuning import CANDIDATE_STEP_RATE, _quick

    base = load_scenario(spec.base, folder)
    assert base.model == "plant"
    again = evaluate(result.spec, _quick(design_scenario(
        result.spec, base, result.design, 2000.0, "minimal")), simulate,
        max_step_rate=CANDIDATE_STEP_RATE)
    for name, value in result.tuned[0].values.items():
        assert again.values[name] == pytest.approx(value, rel=1e-3), name
    [check] = result.checked["minimal"]
    for name in VALVE_LIMITS:
        assert check.values[name] <= getattr(result.spec, name), name
    assert set(result.gains) >= {"k_x", "k_p"}
    assert result.linear["loop_open"]          # the valve centred at rest
    text = result.to_text()
    assert "max_pressure" in text and "max_flow" in text
    scenario = load_scenario(write_tuning(result, tmp_path, folder)[0])
    assert (scenario.controller, scenario.drive.type) == (
        "valve_tracking", "hydraulic")
    assert scenario.valve_tracking.damping_ratio == pytest.approx(
        result.design.damping_ratio)
    assert scenario.valve_tracking.bandwidth_fraction == pytest.approx(
        result.design.bandwidth_fraction)


@pytest.fixture(scope="module")
def electric():
    spec, folder = load_spec("raise_electric")
    return spec, folder, load_scenario(spec.base, folder)


def test_the_default_speed_design_rings_with_the_rated_payload(electric):
    """raise_electric's base (N3_electric) with the speed controller's
    default position gain, a tenth of the speed loop's bandwidth, at 2000
    kg: the 8 Hz mode the frozen analysis finds (docs/guide/analyze.md)
    rings, the platform peaks far beyond the spec's 0.6 m/s^2 (8.57
    measured) and the motor's current saturates at the drive's 40 A. The
    base's own quarter of it (0.0249) raises the lift within every limit;
    the motor's current then peaks at 31.8 A."""
    from lift_drake.simulation import simulate
    from lift_drake.tuning import (CANDIDATE_STEP_RATE, SPEED_LIMITS,
                                   SpeedDesign, _electric_limits, _quick)

    spec, _, base = electric
    spec = _electric_limits(spec, base)
    assert spec.max_current == 40.0
    assert spec.max_motor_speed == pytest.approx(560.0 / 1.5, rel=1e-12)
    runs = {}
    for fraction in (0.1, 0.0249):
        scenario = design_scenario(spec, base, SpeedDesign(fraction, 0.5),
                                   2000.0, "minimal")
        runs[fraction] = evaluate(spec, _quick(scenario), simulate,
                                  max_step_rate=CANDIDATE_STEP_RATE)
    ringing, good = runs[0.1], runs[0.0249]
    assert ringing.smallest[0] == "max_acceleration"
    assert ringing.values["max_acceleration"] > 2 * spec.max_acceleration
    # The inverter clamps the current at I_max: the margin is 0, never
    # below (to round-off of the clamp's smooth edges: none, it is a min).
    assert ringing.margins["max_current"] == pytest.approx(0.0, abs=1e-12)
    assert not good.failure and set(good.values) == set(SPEED_LIMITS)
    assert good.smallest[1] > 0, good.margins


def test_an_electric_base_keeps_its_drive_and_tunes_its_speed_controller(
        electric, tmp_path):
    """A short tuning (5 candidates, the heaviest payload only, checked on
    the minimal model): the winner meets the spec in its checks within
    the current and speed limits, and the tuned scenario keeps the
    electric drive with the speed controller's tuned fraction (no fixed
    position gain)."""
    from dataclasses import replace

    from lift_drake.controllers.speed import position_gain, speed_bandwidth
    from lift_drake.tuning import SPEED_LIMITS, SpeedDesign, write_tuning

    spec, folder, _ = electric
    spec = replace(spec, payload_range=[2000.0, 2000.0], max_evaluations=5,
                   verify_model="minimal")
    result = tune(spec, folder)
    assert isinstance(result.design, SpeedDesign)
    assert result.feasible and result.verified, result.to_text()
    [check] = result.checked["minimal"]
    for name in SPEED_LIMITS:
        assert check.values[name] <= getattr(result.spec, name), name
    text = result.to_text()
    assert "max_current" in text and "max_motor_speed" in text
    # At rest the 'auto' brake holds the lift: the linear check says so.
    assert result.linear["held_at_rest"]
    assert "the held lift's margins" in text
    scenario = load_scenario(write_tuning(result, tmp_path, folder)[0])
    assert (scenario.controller, scenario.drive.type) == (
        "speed_tracking", "electric")
    assert scenario.speed_tracking.position_gain is None
    assert scenario.speed_tracking.bandwidth_fraction == pytest.approx(
        result.design.bandwidth_fraction)
    # The gain the result reports is the one the scenario runs with.
    assert result.gains["k_x"] == pytest.approx(
        position_gain(scenario), rel=1e-12)
    assert position_gain(scenario) == pytest.approx(
        result.design.bandwidth_fraction * speed_bandwidth(scenario),
        rel=1e-12)


@pytest.mark.parametrize("failing_checks", [1, 100])
def test_a_best_candidate_that_fails_its_check_is_passed_over(
        monkeypatch, failing_checks):
    """The best candidate's check failing (made to fail here: the first
    ``failing_checks`` check runs miss max_acceleration by half), the next
    best that met the spec in its runs is checked and becomes the result,
    the better one named; when every one checked fails, the result is the
    best with its failing check."""
    from dataclasses import replace

    import lift_drake.tuning as tuning

    real = tuning.evaluate
    calls = {"checks": 0}

    def evaluate(spec, scenario, simulate_fn, max_wall=None, **budget):
        e = real(spec, scenario, simulate_fn, max_wall, **budget)
        if "max_step_rate" in budget:            # a candidate's run
            return e
        calls["checks"] += 1
        if calls["checks"] <= failing_checks:
            e.margins["max_acceleration"] = -0.5
        return e

    monkeypatch.setattr(tuning, "evaluate", evaluate)
    # Limits wide enough that all 5 candidates meet them (margins of
    # +0.49 to +0.51; the acceleration's binds).
    spec, folder = load_spec("raise_2000kg")
    spec = replace(spec, payload_range=[2000.0, 2000.0], max_evaluations=5,
                   verify_model="minimal", max_acceleration=5.0,
                   max_overshoot=5.0)
    result = tune(spec, folder)
    assert result.feasible
    if failing_checks == 1:
        [passed] = result.passed_over
        assert passed.endswith("max_acceleration on minimal at 2000 kg "
                               "(-50.0%)")
        assert result.verified and calls["checks"] == 2
        assert "a better candidate failed its check" in result.to_text()
        assert result.summary()["passed_over"] == [passed]
    else:
        # The best and CHECK_FALLBACKS runners-up (all 5 candidates meet
        # this spec) checked; the best reported, failing.
        assert calls["checks"] == 1 + tuning.CHECK_FALLBACKS
        assert result.passed_over == [] and result.fails_a_check
        assert result.checked["minimal"][0].margins[
            "max_acceleration"] == -0.5
