"""lift_drake.linalg's banded solves against the dense ones."""

import numpy as np
from scipy.linalg.lapack import dgecon, dgetrf

from lift_drake.linalg import Band, singular_value_ratio


def _scattered_band(n, width, seed=0):
    """A symmetric pattern of half-bandwidth ``width``, its rows and
    columns shuffled, and a random matrix of that pattern."""
    rng = np.random.default_rng(seed)
    order = rng.permutation(n)
    pattern = np.zeros((n, n), bool)
    for i in range(n):
        for j in range(max(0, i - width), min(n, i + width + 1)):
            pattern[order[i], order[j]] = True
    A = np.where(pattern, rng.normal(size=(n, n)), 0.0)
    return pattern, A + A.T + n * np.eye(n) * 0.1


def test_band_finds_the_band_and_solves_as_the_dense_solve():
    pattern, A = _scattered_band(120, 3)
    band = Band(pattern)
    # Reverse Cuthill-McKee recovers a band at most twice as wide.
    assert band.width <= 6 and band.worthwhile
    b = np.random.default_rng(1).normal(size=120)
    x = band.solve(A, b.copy())
    # Both LU with partial pivoting of a matrix of condition ~1e2-1e3:
    # agreement to ~1e-13 relative.
    np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=0,
                               atol=1e-10 * np.abs(x).max())


def test_band_condition_estimate_is_lapacks_dense_one():
    pattern, A = _scattered_band(60, 2, seed=3)
    lu, pivots, _ = dgetrf(A)
    dense = dgecon(lu, np.abs(A).sum(axis=0).max(), norm="1")[0]
    banded = Band(pattern).reciprocal_condition(A)
    # Both are Hager-Higham estimates of the same 1-norm condition number
    # from different factorizations: within a factor 3 (LAPACK's bound is
    # looser; measured: equal to 1e-15).
    assert dense / 3 <= banded <= 3 * dense
    singular = A.copy()
    singular[:, 5] = 0.0
    singular[5, :] = 0.0
    assert Band(pattern).reciprocal_condition(singular) == 0.0


def test_a_dense_pattern_is_not_worth_a_band():
    assert not Band(np.ones((10, 10), bool)).worthwhile


def test_singular_value_ratio_banded_and_dense_agree():
    rng = np.random.default_rng(5)
    # A wide matrix of rows touching neighbouring columns only.
    A = np.zeros((40, 41))
    for i in range(40):
        A[i, i:i + 2] = rng.normal(size=2)
    pattern = (np.abs(A) @ np.abs(A).T) > 0
    band = Band(pattern)
    assert band.worthwhile
    dense, banded = singular_value_ratio(A), singular_value_ratio(A, band)
    assert dense / 2 <= banded <= 2 * dense
    s = np.linalg.svd(A, compute_uv=False)
    # sqrt of a 1-norm condition estimate of A A^T: within a factor
    # sqrt(rows) of sigma_min / sigma_max.
    assert s[-1] / s[0] / np.sqrt(40) <= banded <= s[-1] / s[0] * np.sqrt(40)
