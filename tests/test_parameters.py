import math

import pytest

from lift_drake.io import ConfigError
from lift_drake.parameters import (LiftParameterError,
                                   dump_lift_parameters, load_lift_parameters)
from lift_drake.paths import PAPER_LIFT_YAML


def test_table3_derived_quantities(paper):
    # Table 3 prints three decimals.
    assert round(paper.theta_0, 3) == 0.253
    assert round(paper.s_0, 3) == 1.162
    assert round(paper.theta_e, 3) == 0.985
    assert round(paper.s_e, 3) == 0.663
    # docs/modeling.md: m_e = 2878.66 kg (eq. 35); eqs. 49, 52, 57 by hand.
    assert paper.m_e == pytest.approx(848.88 + 2000 + 2 * 14.148 + 2 * 0.741)
    assert round(paper.m_e, 2) == 2878.66
    assert paper.m_w == pytest.approx(2848.88)
    assert paper.m_v == pytest.approx(0.741 - 2848.88 / 2)
    assert paper.sigma_e == pytest.approx(400.0)


def test_yaml_round_trip(paper, tmp_path):
    path = tmp_path / "lift.yaml"
    paper.inertia.load_mass = 1234.5
    paper.control.proportional_gain = 2.0e6
    dump_lift_parameters(paper, path)
    loaded = load_lift_parameters(path)
    assert loaded == paper


def test_shipped_yaml_is_the_paper(paper):
    assert load_lift_parameters(PAPER_LIFT_YAML) == paper


def test_partial_yaml_keeps_defaults(tmp_path, paper):
    path = tmp_path / "partial.yaml"
    path.write_text("physical: {final_height: 0.9}\n")
    loaded = load_lift_parameters(path)
    assert loaded.physical.final_height == 0.9
    assert loaded.geometry == paper.geometry


@pytest.mark.parametrize("section, name, value, expected", [
    ("geometry", "bar_length", -1.2, "geometry.bar_length = -1.2"),
    ("geometry", "platform_width", 0.0, "geometry.platform_width = 0.0"),
    ("geometry", "roller_diameter", math.nan, "geometry.roller_diameter = nan"),
    ("inertia", "load_mass", -5.0, "inertia.load_mass = -5.0"),
    ("inertia", "bar_mass", math.inf, "inertia.bar_mass = inf"),
    ("inertia", "platform_moments", [1.0, -2.0, 3.0],
     "inertia.platform_moments[Iyy] = -2.0"),
    ("inertia", "roller_moments", [1.0, 2.0], "inertia.roller_moments"),
    ("physical", "viscous_damping", -1.0, "physical.viscous_damping = -1.0"),
    ("physical", "gravity", -9.8, "physical.gravity = -9.8"),
    ("physical", "initial_height", 0.0, "physical.initial_height = 0.0"),
    ("physical", "final_height", 1.2, "physical.final_height = 1.2"),
    ("physical", "final_height", 2.0, "(0, N L) = (0, 1.2)"),
    ("control", "actuation_time", 0.0, "control.actuation_time = 0.0"),
    ("control", "natural_frequency", -5.0, "control.natural_frequency"),
    ("control", "damping_ratio", math.nan, "control.damping_ratio = nan"),
    ("control", "proportional_gain", -1.0, "control.proportional_gain"),
])
def test_invalid_parameter_names_field_and_range(
        paper, section, name, value, expected):
    setattr(getattr(paper, section), name, value)
    with pytest.raises(LiftParameterError) as info:
        paper.validate()
    message = str(info.value)
    assert expected in message
    assert "must" in message and "\n" not in message


def test_invalid_value_in_yaml_is_one_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("inertia: {load_mass: -3}\n")
    with pytest.raises(LiftParameterError, match=r"inertia.load_mass = -3"):
        load_lift_parameters(path)


@pytest.mark.parametrize("text, expected", [
    ("inertia: {load_mas: 3}\n", "load_mas"),
    ("inertia: {load_mass: heavy}\n", "heavy"),
    ("inertia: [1, 2\n", "bad.yaml"),
])
def test_malformed_yaml_is_one_line(tmp_path, text, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_lift_parameters(path)
    assert expected in str(info.value)
    assert "\n" not in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_lift_parameters(tmp_path / "absent.yaml")


def test_heights_and_angles(paper):
    with pytest.raises(LiftParameterError, match=r"height = 1.3 m"):
        paper.theta_of_height(1.3)
    assert paper.theta_of_height(0.6) == pytest.approx(math.asin(0.5))
