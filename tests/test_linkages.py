"""The IFToMM benchmark problems (lift_drake.linkages) through the closed
chain, on what the physics fixes without the benchmarks' reference data."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import SimulatorConfig
from scipy.interpolate import CubicHermiteSpline
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from lift_drake.chain import ChainConfig, simulate_chain
from lift_drake.linkages import bricard_sdf, n_four_bar_sdf, pendulum_sdf
from lift_drake.models.continuous_plant import ClosedChain

G = 9.81


def _config(duration, accuracy, **kwargs):
    return ChainConfig(duration=duration, gravity=G, simulator=SimulatorConfig(
        integration_scheme="runge_kutta5", accuracy=accuracy,
        max_step_size=0.01), **kwargs)


def test_a01_pendulum_period_is_the_closed_form():
    """Released horizontal from rest: T = 4 sqrt(L/g) K(sin^2 45 deg)."""
    run = simulate_chain(pendulum_sdf(), _config(
        2.5, 1e-10, points={"bob": ("bob", (0, 0, 0))}))
    x, vx = run.points["bob"][:, 0], run.points["bob"][:, 3]
    roots = CubicHermiteSpline(run.times, x, vx).roots(extrapolate=False)
    # The bob passes the bottom (x = 0) at T/4 and 3T/4.
    assert len(roots) == 2
    period = 2 * (roots[1] - roots[0])
    expected = 4 * math.sqrt(1.0 / G) * ellipk(0.5)
    # Accuracy 1e-10 relative over 2.5 s, and the 10 ms samples' cubic
    # Hermite interpolation (error ~ dt^4 x'''' / 384 / x' ~ 1e-9 s):
    # measured 4e-10 s.
    assert abs(period - expected) < 1e-8
    assert run.energy_drift < 1e-8          # measured 1e-10
    assert run.statistics["max_closure_residual"] <= 1e-9


def n_four_bar_closed_form(n, times):
    """B0 of the N four-bar on its parallelogram branch: every crank at
    the angle theta from +x, the couplers translating, so that
    ((n + 1) / 3 + n) m L^2 theta'' = -((n + 1) / 2 + n) m g L cos(theta);
    from theta = pi/2 with B0's speed 1 m/s toward +x."""
    k = G * ((n + 1) / 2 + n) / ((n + 1) / 3 + n)
    solution = solve_ivp(lambda t, y: [y[1], -k * math.cos(y[0])],
                         (0, times[-1]), [math.pi / 2, -1.0], t_eval=times,
                         rtol=1e-12, atol=1e-12, method="DOP853")
    return np.cos(solution.y[0]), np.sin(solution.y[0])


@pytest.mark.parametrize("n", [1, 3])
def test_a02_passes_its_singular_positions_on_the_parallelogram_branch(n):
    """Over 5 s the flat position is crossed four times; there the
    mobility jumps from 1 to n + 1 and n other branches of the
    configuration space cross the parallelogram's."""
    chain = ClosedChain(n_four_bar_sdf(n), gravity=G)
    assert chain.partition.rank == 2 * n
    run = simulate_chain(n_four_bar_sdf(n), _config(
        5.0, 1e-10, sample_period=0.05, velocities={"pivot_0": 1.0},
        points={"B0": ("crank_0", (0.5, 0, 0))}))
    x, z = n_four_bar_closed_form(n, run.times)
    b0 = run.points["B0"]
    assert np.ptp(np.unwrap(np.arctan2(b0[:, 2], b0[:, 0]))) > 4 * math.pi
    # Near each passage the closure direction that vanishes is released
    # (its singular value below 1e-4 of the largest) for the ~1e-5 s it
    # takes: B0 stays within 4e-6 m (n = 1) and 1.4e-6 m (n = 3) of the
    # closed form at accuracy 1e-10, the energy within 2.2e-6 and 4.4e-7
    # (J/J); the IFToMM high-precision bound is 1e-3 m.
    assert np.hypot(b0[:, 0] - x, b0[:, 2] - z).max() < 1e-4
    assert run.energy_drift < 1e-5
    assert run.statistics["augmented_lagrangian_evaluations"] > 0
    assert run.statistics["max_closure_residual"] <= 1e-9
    assert run.closure_gap.max() <= 1e-9


def test_a04_bricard_is_overconstrained_and_conserves_energy():
    chain = ClosedChain(bricard_sdf(), gravity=G)
    # Two balls close the sixth revolute: 6 rows on 5 coordinates, of rank
    # 4 (Grubler's count: 0 degrees of freedom; the mechanism has 1).
    assert chain.jacobian(chain.default_positions).shape == (6, 5)
    assert chain.partition.rank == 4
    run = simulate_chain(bricard_sdf(), _config(
        3.0, 1e-10, velocities={"joint_0": 1.0}))
    assert np.ptp(run.positions[:, 0]) > 1.0          # it moves: 3.3 rad
    # Accuracy 1e-10 over 3 s, the closures projected to 1e-10 m: measured
    # 9e-11 (J/J).
    assert run.energy_drift < 1e-8
    assert run.statistics["max_closure_residual"] <= 1e-9


def test_n_four_bar_needs_a_window():
    with pytest.raises(ValueError, match="n = 0"):
        n_four_bar_sdf(0)
