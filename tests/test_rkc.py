"""The Runge-Kutta-Chebyshev step against its closed forms."""

import math

import numpy as np
import pytest

from lift_drake import rkc


@pytest.mark.parametrize("s", [2, 3, 4, 7, 12, 30])
def test_a_step_of_the_linear_equation_is_its_amplification(s):
    # On y' = lambda y one step multiplies y by R_s(lambda h) (the module
    # docstring): the same polynomial, evaluated two ways, so equal to
    # rounding (1e-12 relative: s <= 30 stages of O(1) recurrences).
    beta = rkc.coefficients(s)[2]
    for z in np.linspace(-beta, 0.0, 7):
        y = rkc.step(lambda x, t: [z * x[0]], [1.0], 0.0, 1.0, s)[0]
        assert y == pytest.approx(rkc.amplification(s, z).real,
                                  rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("s", [2, 3, 4, 7, 12, 30])
def test_the_real_stability_interval(s):
    stages, c, beta = rkc.coefficients(s)
    # beta_s ~ 0.65 s^2 (Sommeijer et al. 1997: (2/3)(s^2 - 1)(1 - 2
    # epsilon / 15) to first order in epsilon; 2 % covers its O(eps^2)).
    assert beta == pytest.approx(2 / 3 * (s * s - 1)
                                 * (1 - 2 * rkc.DAMPING / 15), rel=0.02)
    assert c[-1] == pytest.approx(1.0, rel=1e-14)
    # The interval's closed form: |R_s| <= 1 inside (2001 points), = 1 at
    # its end (rounding of T_s(x) ~ cosh(s arccosh|x|): 1e-9), > 1 past
    # it by a thousandth.
    end = rkc.interval(s)
    assert end >= beta
    inside = [abs(rkc.amplification(s, z))
              for z in np.linspace(-end, 0.0, 2001)]
    assert max(inside) <= 1.0 + 1e-9
    assert abs(rkc.amplification(s, -end)) == pytest.approx(1.0, abs=1e-9)
    assert abs(rkc.amplification(s, -1.001 * end)) > 1.0


def test_the_step_is_of_second_order():
    # y' = -5 y + cos t, y(0) = 0: y(t) = (5 cos t + sin t - 5 e^-5t) / 26.
    exact = (5 * math.cos(1) + math.sin(1) - 5 * math.exp(-5)) / 26

    def error(n, s):
        x, h = [0.0], 1.0 / n
        for i in range(n):
            x = rkc.step(lambda y, t: [-5 * y[0] + math.cos(t)], x, i * h,
                         h, s)
        return abs(x[0] - exact)

    for s in (2, 4, 9):
        ratios = [error(n, s) / error(2 * n, s) for n in (40, 80)]
        # Halving h divides a second-order error by 4 (3.6-4.4: the
        # third-order terms at h = 1/40 move it by 5 % for s = 2).
        assert all(3.6 < r < 4.4 for r in ratios), (s, ratios)


def test_the_schedule_is_the_fewest_stable_evaluations():
    spool = [220 * complex(-0.8, 0.6), 220 * complex(-0.8, -0.6)]
    # B1_hydraulic's oil and spool (hydraulic.stiffness) at several
    # periods.
    for rate, period in ((5.5e3, 1e-3), (3.3e3, 1e-3), (5.5e3, 1e-2),
                         (0.0, 1e-3), (5.5e3, 2e-2), (5.5e3, 5e-2)):
        substeps, s = rkc.schedule(rate, spool, period)
        h = period / substeps
        assert rate * h <= rkc.REAL_FRACTION * rkc.interval(s)
        assert all(abs(rkc.amplification(s, m * h)) <= 1 for m in spool)
        # No fewer evaluations would do: every (m, s') with m s' smaller
        # fails one of the conditions.
        for m in range(1, substeps * s):
            for fewer in range(2, (substeps * s - 1) // m + 1):
                h = period / m
                assert not (rate * h <= rkc.REAL_FRACTION
                            * rkc.interval(fewer) and all(
                                abs(rkc.amplification(fewer, z * h)) <= 1
                                for z in spool)), (rate, period, m, fewer)
    assert rkc.schedule(1e9, spool, 1.0, max_evaluations=100) is None


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="s = 1 is invalid"):
        rkc.coefficients(1)
    with pytest.raises(ValueError, match="real_rate = nan is invalid"):
        rkc.schedule(math.nan, [], 1e-3)


def test_the_largest_rate_is_the_schedules_limit():
    # Just below it a schedule exists within the evaluations, and just
    # above none does (1e-9 relative: the bound's own rounding).
    for period, most in ((1e-3, 100), (1e-2, 20), (5e-4, 7)):
        rate = rkc.largest_rate(period, most)
        assert rkc.schedule(rate * (1 - 1e-9), [], period, most) is not None
        assert rkc.schedule(rate * (1 + 1e-9), [], period, most) is None
