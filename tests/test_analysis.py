"""Linear analysis through Drake's Linearize against the closed forms of
eqs. 69-71 (``design.closed_form_margins``).

Tolerances: Linearize differentiates the loop with AutoDiffXd, exactly up
to round-off (1e-12 relative on the poles of a 2x2 system); the crossover
is refined by brentq to 1e-12 in log w, so the margins agree to 1e-9
relative (the phase to 1e-7 deg)."""

import json
import math

import numpy as np
import pytest

from lift_drake.analysis import analyze_loop, scaled_loop, write_analysis
from lift_drake.drives import drive_config
from lift_drake.design import (closed_form_margins, feedback_gains,
                               linearize_at)
from lift_drake.errors import UserError
from lift_drake.scenario import load_scenario


@pytest.fixture(scope="module")
def paper_loop():
    return analyze_loop(load_scenario("A1"))


def test_paper_margins_match_the_closed_form(paper_loop):
    lift = load_scenario("A1").lift
    expected = closed_form_margins(lift, *feedback_gains(lift))
    assert paper_loop.gain_margin_low == pytest.approx(
        expected.gain_margin_low, rel=1e-9)
    assert paper_loop.gain_margin_high == math.inf
    assert paper_loop.crossover_frequency == pytest.approx(
        expected.crossover_frequency, rel=1e-9)
    assert paper_loop.phase_margin == pytest.approx(expected.phase_margin,
                                                    abs=1e-7)
    assert paper_loop.delay_margin == pytest.approx(
        math.radians(expected.phase_margin)
        / expected.crossover_frequency, rel=1e-9)


def test_paper_poles_match_eqs_69_to_71(paper_loop):
    lift = load_scenario("A1").lift
    expected = linearize_at(lift, lift.theta_e, *feedback_gains(lift)).poles
    np.testing.assert_allclose(paper_loop.poles, expected, rtol=1e-9)
    assert paper_loop.stable


def test_gain_margin_is_where_the_loop_turns_unstable(paper_loop):
    """Scaling the controller by the margin puts a pole on the axis."""
    low = paper_loop.gain_margin_low
    for factor, stable in ((1.001, True), (0.999, False)):
        A = scaled_loop(paper_loop.plant, paper_loop.controller_side,
                        low * factor)
        assert bool(np.all(np.linalg.eigvals(A).real < 0)) == stable


def test_broken_loop_closes_to_the_whole_loop():
    """Tracking PID through the actuator's lag: the two sides, built and
    linearized apart, give the whole diagram's poles when closed again."""
    scenario = load_scenario("A1").replace(
        controller="tracking", drive=drive_config(
            "servo", max_force=2.5e5, time_constant=0.01))
    scenario.tracking.integral_gain = 2e6
    loop = analyze_loop(scenario)
    again = np.sort_complex(np.linalg.eigvals(scaled_loop(
        loop.plant, loop.controller_side, 1.0)).astype(complex))
    assert len(loop.poles) == 4       # lift 2, lag 1, integral 1
    np.testing.assert_allclose(again, loop.poles, rtol=1e-9)
    assert loop.stable and 0 < loop.phase_margin < 90
    # The lag costs phase: less margin than the paper's PD alone.
    assert loop.phase_margin < analyze_loop(load_scenario("A1")).phase_margin


def test_zero_integral_gain_leaves_one_decoupled_pole(paper_loop):
    loop = analyze_loop(load_scenario("A1").replace(controller="tracking"))
    assert loop.decoupled_poles == 1
    np.testing.assert_allclose(loop.poles, paper_loop.poles, rtol=1e-9)
    assert loop.gain_margin_low == pytest.approx(paper_loop.gain_margin_low,
                                                 rel=1e-9)


def test_refusals():
    with pytest.raises(UserError, match="model = 'plant' cannot be "
                       "linearized.*use one of minimal"):
        analyze_loop(load_scenario("B1"))
    with pytest.raises(UserError, match="drive.servo.max_force = 10000.0 N "
                       "is below the force that holds"):
        analyze_loop(load_scenario("A1").replace(
            drive=drive_config("servo", max_force=1e4)))


def test_written_summary_and_bode(paper_loop, tmp_path):
    json_path, png_path = write_analysis(paper_loop, tmp_path)
    data = json.loads(json_path.read_text())
    assert data["stable"] is True and data["gain_margin_high"] is None
    assert data["phase_margin"] == pytest.approx(paper_loop.phase_margin)
    assert png_path.stat().st_size > 10_000


def test_a_hydraulic_loop_at_rest_is_open_and_shows_its_resonance():
    """B1_hydraulic at rest at h_e: the valve centred within its overlap
    passes no flow for a small command, so the loop is open there (no
    margins, said in one line, no traceback); the energy states, which
    integrate the pump's power over the relief at rest, drift without
    anything depending on them and are left out. The oil-spring pair is
    the closed form omega_h of ``operating_point`` to 1e-5: it leaves out
    the check valve's seat leakage between the line and the chamber,
    which moves it by 1.1e-6."""
    from lift_drake.drives.hydraulic import operating_point

    scenario = load_scenario("B1_hydraulic").replace(model="minimal")
    loop = analyze_loop(scenario)
    assert loop.loop_open and loop.stable
    assert math.isnan(loop.phase_margin) and math.isnan(loop.gain_margin_low)
    assert "the loop is open here" in loop.to_text()
    omega_h = operating_point(scenario,
                              scenario.lift.physical.final_height
                              ).natural_frequency
    frequencies = [2 * math.pi * f for f, _ in loop.oscillations()]
    assert min(frequencies, key=lambda w: abs(w - omega_h)) == \
        pytest.approx(omega_h, rel=1e-5)


def test_a_pole_on_the_axis_to_round_off_is_not_unstable():
    """B1_hydraulic at rest (valve centred, zeta_h = 0.1) has a pole at
    +3e-15 1/s beside poles of 1e3 1/s: round-off of a pole at 0, which
    decided 'stable: NO' by its sign. A real part above 1e-9 of the
    largest pole's modulus is unstable."""
    from lift_drake.analysis import stable_poles

    assert stable_poles([-1e3 + 200j, -1e3 - 200j, 3e-15])
    assert not stable_poles([-1e3, 2e-6])          # 2e-9 of 1e3
    assert not stable_poles([-1.0, 1e-8 + 1j])      # on a unit scale: 1e-9
    assert stable_poles([])


@pytest.mark.parametrize("damping_ratio, rings", [(0.1, False), (0.5, True)])
def test_the_loop_frozen_along_the_run_predicts_its_ringing(damping_ratio,
                                                            rings):
    """B1_hydraulic empty on the minimal model: its valve controller,
    designed at h_e for a damping ratio of 0.5, rings early in the raise,
    where the chamber is small and the mass at the rod large; at 0.1 (the
    shipped design) it does not. The loop frozen about the run's state
    must say so, and the run must show it: a quiet one peaks below 1
    m/s^2 (0.51 measured, the plan's 0.2 m/s^2 and the valve's start), a
    ringing one takes more than the tuner's 1,000 steps a simulated second
    (at t = 0.25 s; the quiet one takes 463 for its 10 s)."""
    from lift_drake.errors import RunError
    from lift_drake.metrics import peak_acceleration
    from lift_drake.simulation import simulate
    from lift_drake.tuning import CANDIDATE_STEP_RATE

    scenario = load_scenario("B1_hydraulic").replace(model="minimal")
    scenario.lift.inertia.load_mass = 0.0
    scenario.valve_tracking.damping_ratio = damping_ratio
    loop = analyze_loop(scenario)
    assert len(loop.along_run) + loop.along_left_out <= 24
    worst = loop.least_damped
    if rings:
        assert worst is loop.along_run[-1] and worst.grows
        assert not any(m.grows for m in loop.along_run[:-1])
        assert worst.damping_ratio < 0
        assert "expect it to ring" in loop.warnings()[0]
        assert "the loop grows there" in loop.to_text()
        with pytest.raises(RunError, match="more than its budget"):
            simulate(scenario, max_step_rate=CANDIDATE_STEP_RATE)
    else:
        assert len(loop.along_run) + loop.along_left_out == 24
        assert not any(m.grows for m in loop.along_run)
        assert worst.damping_ratio > 0
        assert loop.warnings() == []
        run = simulate(scenario, max_step_rate=CANDIDATE_STEP_RATE)
        assert peak_acceleration(run.time, run["h_dot"]) < 1.0
    summary = loop.summary()["along_run"]
    assert [m["time"] for m in summary] == [m.time for m in loop.along_run]


def test_a_run_that_fails_ends_the_frozen_analysis_in_one_line(monkeypatch):
    """Drake's integrator failing on the way (as a diverging loop can) ends
    the analysis along the run there, reported as simulate() reports it,
    instead of a traceback out of Drake."""
    import lift_drake.simulation as simulation

    real = simulation.make_simulator

    def failing(*args):
        simulator = real(*args)

        class Failing:
            def Initialize(self):
                simulator.Initialize()

            def AdvanceTo(self, t):
                if t > 1.0:
                    raise RuntimeError("Error control wants to select step "
                                       "smaller than minimum allowed\nmore")
                simulator.AdvanceTo(t)
        return Failing()

    monkeypatch.setattr(simulation, "make_simulator", failing)
    loop = analyze_loop(load_scenario("A1"))
    assert loop.along_run and all(m.time <= 1.0 for m in loop.along_run)
    assert loop.along_failure.endswith(
        "Drake's solver failed: Error control wants to select step smaller "
        "than minimum allowed")
    assert any("stopped before the end of its motion" in w
               for w in loop.warnings())


def test_an_electric_drive_held_by_its_brake_at_rest_says_so():
    """N3_electric at rest at h_e: the zero speed command lies within the
    'auto' brake's band (the drive's dead band), so the margins at rest
    are the braked lift's (gain margin x0 down), which the report says; a
    released brake has no dead band, and a force drive none either."""
    from lift_drake.drives import DRIVES

    scenario = load_scenario("N3_electric").replace(model="minimal")
    assert DRIVES.get("electric").dead_band(scenario) == \
        scenario.drive.electric.brake_band
    loop = analyze_loop(scenario, along_run=False)
    assert loop.held_at_rest and not loop.loop_open
    assert loop.gain_margin_low == 0.0        # the brake holds at any gain
    assert "the margins below are those of the lift the drive holds" in \
        loop.to_text()
    scenario.drive.electric.brake = "released"
    assert DRIVES.get("electric").dead_band(scenario) == 0.0
    assert not analyze_loop(load_scenario("A1"),
                            along_run=False).held_at_rest
