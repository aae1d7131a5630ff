"""The IFToMM benchmark problems (lift_drake.linkages) through the closed
chain, on what the physics fixes without the benchmarks' reference data."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import SimulatorConfig
from scipy.interpolate import CubicHermiteSpline
from scipy.special import ellipk

from lift_drake.chain import ChainConfig, simulate_chain
from lift_drake.linkages import (ANDREWS, ANDREWS_REFERENCE, andrews_forces,
                                 andrews_squeezer_sdf, andrews_work,
                                 BRICARD_P3, bricard_sdf, drake_to_benchmark,
                                 n_four_bar_parallelogram_b0,
                                 n_four_bar_sdf, pendulum_sdf)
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
    x, z = n_four_bar_parallelogram_b0(n, run.times, gravity=G)
    b0 = run.points["B0"]
    assert np.ptp(np.unwrap(np.arctan2(b0[:, 2], b0[:, 0]))) > 4 * math.pi
    # Near each passage the closure direction that vanishes is released
    # (its singular value below 1e-4 of the largest) for the ~1e-5 s it
    # takes: B0 stays within 7.4e-7 m (n = 1) and 1.5e-6 m (n = 3) of the
    # closed form at accuracy 1e-10, the energy within 5.0e-7 and 5.7e-7
    # (J/J); the IFToMM high-precision bound is 1e-3 m, the bound
    # on the energy 1e-6.
    assert np.hypot(b0[:, 0] - x, b0[:, 2] - z).max() < 1e-4
    assert run.energy_drift < 1e-6
    assert run.statistics["augmented_lagrangian_evaluations"] > 0
    assert run.statistics["max_closure_residual"] <= 1e-9
    assert run.closure_gap.max() <= 1e-9


def test_a04_bricard_is_overconstrained_and_conserves_energy():
    """A04 as the benchmark places it, released from rest: the sixth
    revolute closed by two balls gives 6 rows on 5 coordinates, of rank 4
    (Grubler's count: 0 degrees of freedom; the mechanism has 1). Gravity
    swings it through its one-parameter motion: joints 0, 2, 4 turn by pi
    and 1, 3 by pi/6 (measured to 1e-5), and along all of it the loop's
    threefold symmetry about the cube's diagonal holds, q0 = q2 = q4 and
    q1 = q3 (to 1e-8: the closures' 1e-10 m over 1 m rods, measured
    8e-11). Accuracy 1e-10 over 10 s: the energy within 1e-8 (measured
    5e-11)."""
    chain = ClosedChain(bricard_sdf(), gravity=G)
    assert chain.jacobian(chain.default_positions).shape == (6, 5)
    assert chain.partition.rank == 4
    run = simulate_chain(bricard_sdf(), _config(
        10.0, 1e-10, points={"P3": BRICARD_P3}))
    q = run.positions
    assert np.abs(run.velocities[0]).max() == 0
    assert np.ptp(q[:, 0]) == pytest.approx(math.pi, abs=1e-4)
    assert np.ptp(q[:, 1]) == pytest.approx(math.pi / 6, abs=1e-4)
    assert np.abs(q[:, [2, 4]] - q[:, [0]]).max() < 1e-8
    assert np.abs(q[:, 3] - q[:, 1]).max() < 1e-8
    assert run.energy_drift < 1e-8
    assert run.statistics["max_closure_residual"] <= 1e-9
    # P3, the end of rod 2, starts at the benchmark's (1, -1, 0).
    assert np.abs(drake_to_benchmark(run.points["P3"][0, :3])
                  - [1.0, -1.0, 0.0]).max() < 1e-12


def test_n_four_bar_needs_a_window():
    with pytest.raises(ValueError, match="n = 0"):
        n_four_bar_sdf(0)


def test_a03_andrews_squeezer_balances_its_energy():
    """30 ms of the squeezer (7 bodies, 3 closures of rank 6 on 7
    coordinates, the crank driven by a torque against a spring): the
    kinetic energy plus the spring's minus the drive's work stays
    constant, and the angles end where the published reference puts
    them."""
    chain = ClosedChain(andrews_squeezer_sdf(), gravity=0.0)
    assert chain.jacobian(chain.default_positions).shape == (9, 7)
    assert chain.partition.rank == 6
    # The plant's mass matrix in the seven angles is the published one
    # (Hairer and Wanner, Section VII.7), to round-off.
    p, a = ANDREWS, ANDREWS["angles"]
    m, inertia = p["m"], p["I"]
    e, zf = p["e"] - p["ea"], p["zf"] - p["fa"]
    published = {
        ("beta", "beta"): m[0] * p["ra"]**2 + m[1] * (
            p["rr"]**2 - 2 * p["da"] * p["rr"] * math.cos(a["theta"])
            + p["da"]**2) + inertia[0] + inertia[1],
        ("theta", "beta"): m[1] * (p["da"]**2 - p["da"] * p["rr"]
                                   * math.cos(a["theta"])) + inertia[1],
        ("gamma", "gamma"): m[2] * (p["sa"]**2 + p["sb"]**2) + inertia[2],
        ("delta", "phi"): m[3] * (e**2 + p["zt"] * e * math.sin(a["phi"]))
        + inertia[3],
        ("delta", "delta"): m[3] * (p["zt"]**2 + 2 * p["zt"] * e
                                    * math.sin(a["phi"]) + e**2)
        + m[4] * (p["ta"]**2 + p["tb"]**2) + inertia[3] + inertia[4],
        ("epsilon", "omega"): m[5] * (zf**2 - p["u"] * zf
                                      * math.sin(a["omega"])) + inertia[5],
        ("epsilon", "epsilon"): m[5] * (zf**2 - 2 * p["u"] * zf
                                        * math.sin(a["omega"]) + p["u"]**2)
        + m[6] * (p["ua"]**2 + p["ub"]**2) + inertia[5] + inertia[6]}
    plant, context = chain._plant_context(float, q=chain.sdf_positions)
    M = plant.CalcMassMatrix(context)
    index = {n.removesuffix("_q"): k for k, n in enumerate(
        plant.GetPositionNames(add_model_instance_prefix=False))}
    for (i, j), value in published.items():
        assert M[index[i], index[j]] == pytest.approx(value, rel=1e-12)
    config = _config(0.03, 1e-8, sample_period=3e-4)
    config.simulator.max_step_size = 1e-3
    run = simulate_chain(andrews_squeezer_sdf(), config,
                         applied_force=andrews_forces)
    # Its closures' singular values keep their ratio within 25 % along
    # this motion: the singular-passage watch stays off.
    assert run.statistics["augmented_lagrangian_evaluations"] == 0
    plant = chain.plant
    context = plant.CreateDefaultContext()
    beta_0 = ANDREWS["angles"]["beta"]
    balance = []
    for q, v in zip(run.positions, run.velocities):
        plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))
        balance.append(plant.CalcKineticEnergy(context)
                       + andrews_work(plant, context, beta_0))
    balance = np.array(balance)
    # The drive does 0.5 J of work; the balance holds to 9e-11 J (measured;
    # bound: accuracy 1e-8 relative per step over its ~660 steps).
    work = ANDREWS["mom"] * np.ptp(run.positions[:, 0])
    assert work > 0.4
    assert np.abs(balance - balance[0]).max() < 1e-6 * work
    names = [n.removesuffix("_q") for n in run.position_names]
    for k, name in enumerate(names):
        angle = run.positions[-1, k] + ANDREWS["angles"][name]
        # Accuracy 1e-8 relative over 15.8 rad of crank: measured 1e-9 rad.
        assert angle == pytest.approx(
            ANDREWS_REFERENCE["angles"][name], abs=1e-6)
    assert run.statistics["max_closure_residual"] <= 1e-9
