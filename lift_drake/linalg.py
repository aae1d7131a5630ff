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


def singular_value_ratio(A: np.ndarray, band=None) -> float:
    """An estimate of sigma_min / sigma_max of ``A`` (rows <= columns): the
    square root of the reciprocal condition number of A A^T, from its
    Cholesky factor by LAPACK (dpotrf, dpocon: O(m^3) and O(m^2) for m
    rows, far less than an SVD), or from its band LU (``band``: a ``Band``
    of A A^T's pattern, where it is ``worthwhile``); 0 where A A^T is
    singular."""
    from scipy.linalg.lapack import dpocon, dpotrf

    G = A @ A.T
    if band is not None and band.worthwhile:
        return float(np.sqrt(band.reciprocal_condition(G)))
    factor, info = dpotrf(G)
    if info:
        return 0.0
    rcond, info = dpocon(factor, np.abs(G).sum(axis=0).max())
    return float(np.sqrt(rcond)) if info == 0 else 0.0


BAND_FRACTION = 0.25
"""A banded solve replaces the dense one where the reordered matrix's
half-bandwidth is below this fraction of its size: LAPACK's band LU costs
O(n b^2) against the dense LU's O(n^3), and below a quarter it also wins on
the gathering of the band (measured on the IFToMM N four-bar: N = 40, 161
unknowns of half-bandwidth 6)."""


class Band:
    """A square matrix's structural sparsity ``pattern`` (bool, symmetric)
    reordered by reverse Cuthill-McKee (George and Liu, Computer Solution
    of Large Sparse Positive Definite Systems, 1981) into a band of
    half-bandwidth ``width``: the matrices of that pattern are then solved
    and their condition estimated by LAPACK's band routines (dgbsv,
    dgbtrf, dgbcon), in O(n width^2). The entries outside the pattern must
    be zero in every matrix given (the pattern is structural)."""

    def __init__(self, pattern: np.ndarray):
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        pattern = np.asarray(pattern, bool)
        self.size = n = len(pattern)
        self.order = (reverse_cuthill_mckee(csr_matrix(pattern),
                                            symmetric_mode=True)
                      if n else np.zeros(0, int)).astype(int)
        i, j = np.nonzero(pattern[np.ix_(self.order, self.order)])
        self.width = w = int(np.abs(i - j).max()) if len(i) else 0
        # LAPACK's band storage: A[i, j] at ab[2 w + i - j, j] (its first
        # w rows are the LU's room for the row interchanges).
        self._band_index = (2 * w + i - j, j)
        self._source = (self.order[i], self.order[j])
        self._shape = (3 * w + 1, n)

    @property
    def worthwhile(self) -> bool:
        """Whether the banded solve beats the dense one (``BAND_FRACTION``)."""
        return self.width < BAND_FRACTION * self.size

    def _band(self, A):
        ab = self.storage()
        ab[self._band_index] = A[self._source]
        return ab

    def storage(self) -> np.ndarray:
        """LAPACK's band storage of the pattern, zero: fill it at
        ``entries`` (``solve_stored``), without a dense matrix."""
        return np.zeros(self._shape)

    @property
    def entries(self) -> tuple:
        """((storage rows, columns), (matrix rows, columns)) of the
        pattern's entries: A[matrix] goes to the storage at storage."""
        return self._band_index, self._source

    def solve(self, A: np.ndarray, b: np.ndarray) -> np.ndarray:
        """x with A x = b (LU with partial pivoting in the band)."""
        return self.solve_stored(self._band(A), b)

    def solve_stored(self, ab: np.ndarray, b: np.ndarray) -> np.ndarray:
        """x with A x = b, A given in its band storage ``ab`` (``storage``,
        filled at ``entries``; overwritten)."""
        from scipy.linalg.lapack import dgbsv

        w = self.width
        _, _, y, info = dgbsv(w, w, ab, b[self.order],
                              overwrite_ab=1, overwrite_b=1)
        if info > 0:
            raise np.linalg.LinAlgError("singular matrix")
        x = np.empty_like(y)
        x[self.order] = y
        return x

    def reciprocal_condition(self, A: np.ndarray) -> float:
        """LAPACK's estimate of 1 / (|A|_1 |A^-1|_1); 0 where A is
        singular."""
        from scipy.linalg.lapack import dgbcon, dgbtrf

        w, ab = self.width, self._band(A)
        norm = float(np.abs(ab).sum(axis=0).max())   # A's columns, reordered
        lu, pivots, info = dgbtrf(ab, w, w, overwrite_ab=1)
        if info > 0:
            return 0.0
        rcond, info = dgbcon(w, w, lu, pivots, norm)
        return float(rcond) if info == 0 else 0.0
