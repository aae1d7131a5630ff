"""Small dense linear algebra shared by the constrained models."""

from dataclasses import dataclass

import numpy as np


@dataclass
class Partition:
    """What Gaussian elimination with full pivoting finds in a constraint
    Jacobian C_q (eq. 161): its rank, the independent rows, and the
    dependent (pivot) and independent (free) coordinates."""

    rank: int
    independent_rows: np.ndarray
    dependent_coordinates: np.ndarray
    independent_coordinates: np.ndarray


def partition(A: np.ndarray, tolerance: float = 1e-9,
              first_rows=()) -> Partition:
    """Gaussian elimination with full pivoting on a copy of ``A``: a pivot
    below ``tolerance`` times max|A| ends it. Rows in ``first_rows`` are
    eliminated before the others (so all of them are kept)."""
    A = np.array(A, float)
    rows = list(range(A.shape[0]))
    cols = list(range(A.shape[1]))
    first = set(first_rows)
    pivot_rows, pivot_cols = [], []
    scale = np.abs(A).max() if A.size else 0.0
    while rows and cols:
        candidates = [r for r in rows if r in first] or rows
        sub = np.abs(A[np.ix_(candidates, cols)])
        r, c = np.unravel_index(np.argmax(sub), sub.shape)
        if sub[r, c] <= tolerance * scale:
            break
        row, col = candidates[r], cols[c]
        pivot_rows.append(row)
        pivot_cols.append(col)
        rows.remove(row)
        cols.remove(col)
        factors = A[rows, col] / A[row, col]
        A[rows] -= np.outer(factors, A[row])
    return Partition(rank=len(pivot_rows),
                     independent_rows=np.array(sorted(pivot_rows), int),
                     dependent_coordinates=np.array(sorted(pivot_cols), int),
                     independent_coordinates=np.array(sorted(cols), int))


def solve(A, b):
    """x with A x = b: numpy for floats; Gaussian elimination with partial
    pivoting on the values for object arrays (AutoDiffXd, whose numpy
    arrays numpy's LAPACK cannot take)."""
    A, b = np.asarray(A), np.asarray(b)
    if A.dtype != object and b.dtype != object:
        return np.linalg.solve(A, b)
    A = np.array(A, dtype=object)
    x = np.array(b, dtype=object).reshape(len(b), -1)
    n = len(A)

    def value(a):
        return a.value() if hasattr(a, "value") else float(a)

    for k in range(n):
        p = k + int(np.argmax([abs(value(A[i, k])) for i in range(k, n)]))
        if p != k:
            A[[k, p]], x[[k, p]] = A[[p, k]], x[[p, k]]
        for i in range(k + 1, n):
            factor = A[i, k] / A[k, k]
            A[i, k:] = A[i, k:] - factor * A[k, k:]
            x[i] = x[i] - factor * x[k]
    for k in range(n - 1, -1, -1):
        x[k] = (x[k] - A[k, k + 1:] @ x[k + 1:]) / A[k, k]
    return x.reshape(np.shape(b))


def lu_factor(A: np.ndarray):
    """(LU, pivots, reciprocal condition number in the 1-norm) of the
    square matrix ``A`` by LAPACK (dgetrf, dgecon): the condition estimate
    costs O(n^2) after the O(n^3) factorization; 0 for a singular ``A``."""
    from scipy.linalg.lapack import dgecon, dgetrf

    lu, pivots, info = dgetrf(A)
    if info > 0:
        return lu, pivots, 0.0
    rcond, _ = dgecon(lu, np.abs(A).sum(axis=0).max(), norm="1")
    return lu, pivots, float(rcond)


def lu_solve(factor, b: np.ndarray) -> np.ndarray:
    """x with A x = b from ``lu_factor(A)``."""
    from scipy.linalg.lapack import dgetrs

    lu, pivots, _ = factor
    return dgetrs(lu, pivots, b)[0]


def singular_value_ratio(A: np.ndarray) -> float:
    """An estimate of sigma_min / sigma_max of ``A`` (rows <= columns): the
    square root of the reciprocal condition number of A A^T, from its
    Cholesky factor by LAPACK (dpotrf, dpocon: O(m^3) and O(m^2) for m
    rows, far less than an SVD); 0 where A A^T is singular."""
    from scipy.linalg.lapack import dpocon, dpotrf

    G = A @ A.T
    factor, info = dpotrf(G)
    if info:
        return 0.0
    rcond, info = dpocon(factor, np.abs(G).sum(axis=0).max())
    return float(np.sqrt(rcond)) if info == 0 else 0.0
