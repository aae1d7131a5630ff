"""Lowering the lift: a descent ran with exit 0 and printed an overshoot
of 233 % and a rise time of 0 s. Its metrics are now mirrored about the
travel (``lift_drake.metrics``): the 10-90 % fall time, the overshoot
below h_e, and they are checked against the closed form of a second-order
response, on the metric functions and on the minimal model."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from lift_drake.metrics import overshoot, run_metrics, travel_time
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate


def response(t, start, final, zeta, omega):
    """The step response of y'' + 2 zeta omega y' + omega^2 y = omega^2 y_e
    from rest at y_0 (underdamped)."""
    wd = omega * math.sqrt(1 - zeta**2)
    r = np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta / math.sqrt(
        1 - zeta**2) * np.sin(wd * t))
    return final + (start - final) * r


def closed_form(start, final, zeta, omega):
    """(10-90 % travel time, overshoot in % of y_e) of ``response``."""
    wd = omega * math.sqrt(1 - zeta**2)

    def fraction(t):             # the share of the travel done at t
        return (response(t, start, final, zeta, omega) - start) / \
            (final - start)

    first_peak = math.pi / wd
    t10 = brentq(lambda t: fraction(t) - 0.1, 0.0, first_peak)
    t90 = brentq(lambda t: fraction(t) - 0.9, 0.0, first_peak)
    peak = abs(final - start) * math.exp(-zeta * math.pi
                                         / math.sqrt(1 - zeta**2))
    return t90 - t10, peak / final * 100.0


@pytest.mark.parametrize("start, final", [(0.3, 1.0), (1.0, 0.3)])
def test_metric_functions_against_the_closed_form(start, final):
    """Raise and its mirror: the same travel time and overshoot (sampled
    at 10 us: the interpolation error of the crossings is below 1e-9 s)."""
    zeta, omega = 0.4, 6.0
    t = np.linspace(0.0, 5.0, 500_001)
    y = response(t, start, final, zeta, omega)
    expected_time, expected_overshoot = closed_form(start, final, zeta,
                                                    omega)
    assert travel_time(t, y, start, final) == pytest.approx(
        expected_time, abs=1e-8)
    assert overshoot(y, start, final) == pytest.approx(
        expected_overshoot, rel=1e-9)
    assert overshoot(y, start, final) > 0


def _small_motion(start, final):
    """The minimal model from rest at ``start`` to ``final`` under the
    paper's PD designed for f_n = 2 Hz, xi = 0.5 at h_e (eqs. 72-75), its
    feedforward a near step (T_a = 1 ms)."""
    scenario = load_scenario("A1").replace(name="small", duration=3.0,
                                           output_period=1e-4)
    lift = scenario.lift
    lift.physical.initial_height, lift.physical.final_height = start, final
    lift.control.natural_frequency, lift.control.damping_ratio = 2.0, 0.5
    lift.control.actuation_time = 1e-3
    return run_metrics(simulate(scenario.validate()))


def test_a_descent_on_the_minimal_model_mirrors_the_closed_form():
    """A 1 cm descent to h_e = 0.5 m: the loop linearized at theta_e has
    f_n = 2 Hz and xi = 0.5 exactly (the gains are designed there), so
    h(t) is the closed form's to first order in the travel. Tolerances:
    the nonlinearity over 1 cm of a 0.5 m height (the lever dh/dtheta and
    eq. 39 change by 2 % over it, of which the response's timing and
    peak see a fraction: measured 0.6 % and 0.2 %) and the 1 ms
    feedforward ramp."""
    descent = _small_motion(0.51, 0.50)
    raise_ = _small_motion(0.49, 0.50)
    travel, peak = closed_form(0.51, 0.50, 0.5, 2 * math.pi * 2.0)
    assert descent.descent and not raise_.descent
    assert descent.rise_time == pytest.approx(travel, rel=0.015)
    assert descent.maximum_overshoot == pytest.approx(peak, rel=0.01)
    # The raise of the same travel overshoots as much, above h_e.
    assert raise_.maximum_overshoot == pytest.approx(
        descent.maximum_overshoot, rel=0.01)
    assert descent.steady_state_error < 1e-6


def test_the_reported_descent_is_no_longer_garbage(tmp_path):
    """initial_height 1.0, final_height 0.3 (the reported case): no 233 %
    overshoot and no 0 s rise time."""
    scenario = load_scenario("A1").replace(duration=3.0)
    scenario.lift.physical.initial_height = 1.0
    scenario.lift.physical.final_height = 0.3
    metrics = run_metrics(simulate(scenario.validate()))
    assert metrics.descent
    assert 0 < metrics.maximum_overshoot < 10
    assert 0.05 < metrics.rise_time < 1.0
