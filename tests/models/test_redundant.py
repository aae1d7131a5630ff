"""The redundant-coordinate model of Section 5."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from lift_drake.design import equilibrium_force_at_height
from lift_drake.diagram import build_diagram
from lift_drake.mechanism import (dump_mechanism, load_mechanism,
                                  lift_mechanism)
from lift_drake.parameters import LiftParameterError
from lift_drake.paths import PAPER_MECHANISM_YAML
from lift_drake.models.redundant import (RedundantFormulation,
                                        euler_parameters_from_rotation,
                                        rotation_from_euler, rotation_matrix)
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate


@pytest.fixture
def formulation(paper):
    return RedundantFormulation(lift_mechanism(paper))


def test_counts_and_rank(paper, formulation):
    q0 = formulation.initial_positions()
    assert formulation.n_q == 63                      # eq. (80)
    assert formulation.n_c == 79                      # eq. (159): 9 + 70
    assert len(formulation.constraints(q0)) == 79
    for height in (paper.physical.initial_height,
                   paper.physical.final_height):
        f = RedundantFormulation(lift_mechanism(paper, height))
        analysis = f.analyse(f.initial_positions())
        assert analysis.rank == 62                    # Section 5.4
        assert len(analysis.independent_rows) == 62   # n_c-bar
        assert len(analysis.independent_coordinates) == 1   # n_f
        assert f.n_q + len(analysis.independent_rows) == 125   # n_a
        # All 9 normalizations are independent.
        assert set(range(9)) <= set(analysis.independent_rows)
        # The pivoting agrees with the SVD rank.
        Cq = f.constraint_terms(f.initial_positions())[1]
        assert np.linalg.matrix_rank(Cq) == 62


def test_table4_initial_state_satisfies_all_constraints(formulation):
    # theta_0 and s_0 are computed from h_0 (not Table 3's rounded values).
    C = formulation.constraints(formulation.initial_positions())
    assert np.abs(C).max() < 1e-12


def test_euler_parameters(paper):
    rng = np.random.default_rng(87)
    for _ in range(20):
        euler = rng.uniform(-3, 3, 3)
        A = rotation_from_euler(euler)
        theta = euler_parameters_from_rotation(A)
        # eq. (97) divides by 4 p0: a few ulps amplified by 1 / p0
        assert np.linalg.norm(theta) == pytest.approx(1.0, abs=1e-13)
        np.testing.assert_allclose(rotation_matrix(theta), A, atol=1e-13)
    # p0 = 0 branch of eq. (98): a half turn about x.
    theta = euler_parameters_from_rotation(rotation_from_euler(
        [math.pi, 0, 0]))
    np.testing.assert_allclose(np.abs(theta), [0, 1, 0, 0], atol=1e-12)


def test_jacobian_and_quadratic_term(formulation):
    """C_q by central differences (error O(eps^2) ~ 1e-14) and
    C'' = C_q q'' + kappa along a quadratic path (second difference,
    truncation O(h^2) with h = 1e-4)."""
    q0 = formulation.initial_positions()
    rng = np.random.default_rng(160)
    dq = 1e-7 * rng.normal(size=63)
    _, Cq, _ = formulation.constraint_terms(q0)
    central = (formulation.constraints(q0 + dq)
               - formulation.constraints(q0 - dq)) / 2
    assert np.abs(central - Cq @ dq).max() < 1e-13
    v, a, h = rng.normal(size=63), rng.normal(size=63), 1e-4
    path = lambda t: formulation.constraints(q0 + v * t + 0.5 * a * t * t)
    second = (path(h) - 2 * path(0) + path(-h)) / h**2
    _, Cq, kappa = formulation.constraint_terms(q0, v)
    assert np.abs(second - (Cq @ a + kappa)).max() < 1e-5


@pytest.mark.parametrize("height", [0.2, 0.6, 1.0, 1.15])
def test_statics_residual_accelerations(paper, height):
    f = RedundantFormulation(lift_mechanism(paper, height))
    q = f.initial_positions()
    analysis = f.analyse(q)
    F = equilibrium_force_at_height(paper, height)
    for method in ("augmented", "partitioned"):
        at_rest = f.accelerations(q, np.zeros(63), F, analysis, method)
        # Exact statics: round-off of the solves (forces ~3e4 N).
        assert np.abs(at_rest).max() < 1e-9
        off = f.accelerations(q, np.zeros(63), 1.001 * F, analysis, method)
        assert np.abs(off).max() > 1e-4


def test_partitioned_solve_equals_augmented(formulation):
    q = formulation.initial_positions()
    analysis = formulation.analyse(q)
    rng = np.random.default_rng(164)
    # A consistent velocity: project a random one by GCP.
    q, v, _ = formulation.project(q, rng.normal(size=63), analysis)
    a = formulation.accelerations(q, v, -5e4, analysis, "augmented")
    b = formulation.accelerations(q, v, -5e4, analysis, "partitioned")
    # Two factorizations of the same equations: round-off relative to
    # |q''| times the conditioning of C_d (~1e3).
    np.testing.assert_allclose(a, b, atol=1e-9 * np.abs(a).max())
    with pytest.raises(ValueError, match="method = 'lu'"):
        formulation.accelerations(q, v, 0.0, analysis, "lu")


@pytest.mark.parametrize("stages", [1, 3])
def test_augmented_band_covers_the_matrix_and_solves_as_dense(paper, stages):
    """Eq. (164)'s augmented matrix solved in its band (``linalg.Band``):
    at random states (off the constraint manifold too, where no entry is
    zero by accident) every nonzero lies in the band's structural
    pattern, the band is narrow (half-bandwidth 22 of 125 for the
    paper's lift, 26 of 237 for three stages), and q'' equals numpy's
    dense LU to round-off: two pivoted LUs of a matrix of condition ~1e6,
    1e-10 of |q''|."""
    from dataclasses import replace

    params = replace(paper, geometry=replace(paper.geometry, stages=stages))
    formulation = RedundantFormulation(lift_mechanism(params))
    q0 = formulation.initial_positions()
    analysis = formulation.analyse(q0)
    rows = analysis.independent_rows
    band = formulation._augmented_band(rows).band
    n, m = formulation.n_q, len(rows)
    assert band.worthwhile and band.size == n + m
    order = np.argsort(band.order)
    rng = np.random.default_rng(stages)
    for _ in range(3):
        q = q0 + 0.1 * rng.normal(size=n)
        v = rng.normal(size=n)
        Cq, kappa, M, Q = formulation.dynamics_terms(q, v, -5e4)
        A = np.block([[M, Cq[rows].T], [Cq[rows], np.zeros((m, m))]])
        i, j = np.nonzero(A)
        assert np.abs(order[i] - order[j]).max() <= band.width
        dense = np.linalg.solve(A, np.concatenate([Q, -kappa[rows]]))[:n]
        banded = formulation.accelerations(q, v, -5e4, analysis)
        np.testing.assert_allclose(banded, dense,
                                   atol=1e-10 * np.abs(dense).max())


def test_mechanism_yaml(paper, tmp_path):
    assert load_mechanism(PAPER_MECHANISM_YAML) == lift_mechanism(paper)
    path = tmp_path / "m.yaml"
    dump_mechanism(lift_mechanism(paper), path)
    assert load_mechanism(path) == lift_mechanism(paper)
    path.write_text("joints: [{type: spherical}]\nbodies: [{mass: 1}]\n")
    with pytest.raises(LiftParameterError, match="type = 'spherical'"):
        load_mechanism(path)


def test_constraints_hold_along_b1(paper):
    """GCP after every step: the state the integrator holds never violates
    the 79 constraints by more than one step's drift."""
    scenario = load_scenario("B1").replace(model="redundant")
    built = build_diagram(scenario)
    context = built.create_context()
    simulator = Simulator(built.diagram, context)
    ApplySimulatorConfig(scenario.simulator, simulator)
    model_context = built.model.GetMyContextFromRoot(context)
    worst = 0.0
    for t in np.linspace(0.01, scenario.duration, 200):
        simulator.AdvanceTo(t)
        z = model_context.get_continuous_state_vector().CopyToVector()
        worst = max(worst, np.abs(built.model.formulation.constraints(
            z[:63])).max())
    assert worst < 1e-9
    assert simulator.get_integrator().get_num_steps_taken() > 100


def test_b1_agrees_with_minimal_model(paper):
    """Both models integrated with error control at accuracy 1e-8 (Table 7)
    and sampled from dense output: they agree to the integrators' error
    (measured 1e-7 m), far tighter than the compliant SDF plant (3.6e-3 m
    at 1 ms)."""
    b1 = load_scenario("B1")
    redundant = simulate(b1.replace(model="redundant"))
    minimal = simulate(b1.replace(model="minimal"))
    assert np.array_equal(redundant.time, minimal.time)
    assert np.abs(redundant["h"] - minimal["h"]).max() < 1e-6
    assert np.abs(redundant["theta"] - minimal["theta"]).max() < 1e-6
    assert np.abs(redundant["s"] - minimal["s"]).max() < 1e-6
    # Its own kinematics are consistent: h = L sin(theta), s = L cos(theta).
    np.testing.assert_allclose(redundant["h"],
                               paper.L * np.sin(redundant["theta"]),
                               atol=1e-9)
    assert abs(redundant["h"][-1] - 1.0) < 1e-8


def test_model_rejects_an_unknown_method(paper):
    from lift_drake.models.redundant import RedundantLiftModel

    with pytest.raises(ValueError, match="method = 'lu' is invalid"):
        RedundantLiftModel(lift_mechanism(paper), method="lu")
