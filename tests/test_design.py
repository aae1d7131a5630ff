import math

import pytest

from lift_drake.design import (design_gains, design_summary,
                               equilibrium_force, feedback_gains,
                               final_force, initial_force, linearize_at)
from lift_drake.parameters import LiftParameterError, LiftParameters


def test_table3_gains(paper):
    k_c, sigma_c = design_gains(paper, 5.0, 2.0)
    # Table 3 prints four significant digits.
    assert f"{k_c:.3e}" == "1.308e+06"
    assert f"{sigma_c:.3e}" == "1.610e+05"
    # docs/modeling.md gives five.
    assert f"{k_c:.4e}" == "1.3082e+06"
    assert f"{sigma_c:.4e}" == "1.6099e+05"
    assert feedback_gains(paper) == (k_c, sigma_c)


def test_explicit_gains_override_design(paper):
    paper.control.proportional_gain = 3.924e6
    assert feedback_gains(paper)[0] == 3.924e6
    assert feedback_gains(paper)[1] == pytest.approx(1.6099e5, rel=1e-4)


def test_equilibrium_forces(paper):
    # Eq. (39) and the signs of docs/modeling.md.
    for theta in (0.1, paper.theta_0, 0.7, paper.theta_e, 1.4):
        expected = -paper.m_e * paper.g * math.cos(theta) / math.sin(theta)
        assert equilibrium_force(paper, theta) == pytest.approx(
            expected, rel=1e-14)
    assert initial_force(paper) == pytest.approx(-1.0934e5, rel=1e-4)
    assert final_force(paper) == pytest.approx(-1.8726e4, rel=1e-4)
    assert final_force(paper) == pytest.approx(
        -paper.m_e * paper.g / math.tan(paper.theta_e), rel=1e-14)


def test_linearization_at_theta_e(paper):
    k_c, sigma_c = design_gains(paper, 5.0, 2.0)
    lin = linearize_at(paper, paper.theta_e, k_c, sigma_c)
    assert lin.inertia == pytest.approx(1284.3, abs=0.05)   # docs/modeling.md
    assert lin.natural_frequency == pytest.approx(5.0, rel=1e-12)
    assert lin.damping_ratio == pytest.approx(2.0, rel=1e-12)
    # Overdamped: two real poles -omega (xi -+ sqrt(xi^2 - 1)).
    omega = 2 * math.pi * 5.0
    expected = sorted([-omega * (2 + math.sqrt(3)), -omega * (2 - math.sqrt(3))])
    assert [p.real for p in lin.poles] == pytest.approx(expected, rel=1e-12)


def test_open_loop_is_unstable(paper):
    # Eq. (71) with k_c = 0: k_e = -m_e g L / sin(theta_e) < 0 (docs/modeling.md).
    lin = linearize_at(paper, paper.theta_e, 0.0, 0.0)
    assert lin.stiffness == pytest.approx(
        -paper.m_e * paper.g * paper.L / math.sin(paper.theta_e), rel=1e-12)
    assert max(p.real for p in lin.poles) > 0
    assert math.isnan(lin.natural_frequency)


@pytest.mark.parametrize("theta", [0.0, -0.1, math.pi / 2, 2.0, math.nan])
def test_angle_outside_range(paper, theta):
    with pytest.raises(LiftParameterError, match=r"theta = .* \(0, pi/2\)"):
        equilibrium_force(paper, theta)


def test_summary_text(paper):
    text = design_summary(paper).to_text()
    for label in ("theta_0", "theta_e", "s_0", "s_e", "F_0", "F_e",
                  "I-bar_e closed loop", "k-bar_e closed loop",
                  "sigma-bar_e closed loop", "k_c", "sigma_c", "poles"):
        assert label in text
    assert "1.30821e+06" in text
    # The statics table's open-loop stiffness has another name than the
    # design's closed-loop one.
    from lift_drake.design import statics_table, statics_text

    statics = statics_text(statics_table(paper, [1.0]))
    assert "k_open" in statics and "k-bar_e" not in statics


def test_statics_table(paper):
    from lift_drake.design import statics_table, statics_text

    rows = statics_table(paper, [0.3, 0.6, 1.0])
    for row in rows:
        theta = math.asin(row["height"] / paper.L)
        assert row["theta"] == pytest.approx(theta, rel=1e-15)
        assert row["actuator_position"] == pytest.approx(
            paper.L * math.cos(theta), rel=1e-15)
        assert row["stroke"] == pytest.approx(
            paper.L * math.cos(theta) - paper.s_0, abs=1e-15)
        assert row["lever"] == pytest.approx(-paper.L * math.sin(theta),
                                             rel=1e-15)
        assert row["holding_force"] == pytest.approx(
            -paper.m_e * paper.g / math.tan(theta), rel=1e-14)
        assert row["open_loop_stiffness"] == pytest.approx(
            -paper.m_e * paper.g * paper.L / math.sin(theta), rel=1e-12)
    # docs/modeling.md: e-folding time about 0.18 s at theta_e.
    assert rows[-1]["e_folding_time"] == pytest.approx(0.18, abs=0.005)
    assert len(statics_text(rows).splitlines()) == 4


def test_summary_of_a_cylinder_lift_gives_its_lengths():
    from lift_drake.scenario import load_scenario

    lift = load_scenario("N3_cylinder").lift
    text = design_summary(lift).to_text()
    # l = |P - G| at h_0 and h_e (scenarios/N3_cylinder.yaml: 0.353, 0.757)
    assert "l_0" in text and "0.352554" in text
    assert "l_e" in text and "0.756973" in text
    assert "l_0" not in design_summary(load_scenario("A1").lift).to_text()


def test_the_summary_cites_table_3_only_for_the_papers_lift():
    """Table 3 lists the paper's angles and roller positions: a user's own
    lift gets the same quantities labelled by where they are taken."""
    from lift_drake.scenario import load_scenario

    paper = design_summary(LiftParameters()).to_text()
    assert paper.count("(Table 3)") == 4
    own = design_summary(load_scenario("N3_cylinder").lift).to_text()
    assert "Table 3" not in own
    assert "theta_0" in own and "(at h_0)" in own and "(at h_e)" in own
