"""Runge-Kutta-Chebyshev steps: an explicit second-order method whose
real stability interval grows with the square of its stages, for a
system stepped beside a discrete model whose stiff modes are real (the
hydraulic drive's oil volumes relaxing through their orifices).

The damped second-order scheme of Sommeijer, Shampine and Verwer, "RKC:
an explicit solver for parabolic PDEs", J. Comput. Appl. Math. 88 (1997)
315-326, eqs. (2.1)-(2.4) and (2.6), with their damping epsilon = 2/13:
with w0 = 1 + epsilon / s^2, w1 = T_s'(w0) / T_s''(w0), b_j = T_j''(w0) /
T_j'(w0)^2 (b_0 = b_1 = b_2) and a_j = 1 - b_j T_j(w0) (T_j Chebyshev's
polynomials of the first kind)::

    Y_0 = y_n,  Y_1 = Y_0 + mu~_1 h F_0,
    Y_j = (1 - mu_j - nu_j) Y_0 + mu_j Y_(j-1) + nu_j Y_(j-2)
          + mu~_j h F_(j-1) + gamma~_j h F_0,          j = 2..s,
    y_(n+1) = Y_s,

F_j = f(t_n + c_j h, Y_j), mu~_1 = b_1 w1, mu_j = 2 b_j w0 / b_(j-1),
nu_j = -b_j / b_(j-2), mu~_j = 2 b_j w1 / b_(j-1), gamma~_j = -a_(j-1)
mu~_j. Its amplification on y' = lambda y is R_s(z) = a_s + b_s T_s(w0 +
w1 z), z = lambda h, of modulus at most 1 on [-beta_s, 0], beta_s = (1 +
w0) T_s''(w0) / T_s'(w0), about 0.65 s^2, where the argument of T_s
sweeps [-1, w0] (Heun's method, at two evaluations a step, covers [-2,
0]): s evaluations a step cover about 0.65 s^2, where Heun's substeps
cover s. Beyond -beta_s, |T_s| grows: the interval ends where R_s = 1 (s
even: T_s = T_s(w0), the argument at -w0) or -1 (s odd: T_s = T_s(w0) -
2 / b_s), which ``interval`` solves in closed form (for s = 3, 1.18
beta_s). Near the origin the region is Runge-Kutta 2's, so a damped
oscillation of small omega h is stable too (``schedule`` checks it).
"""

import functools
import math

DAMPING = 2.0 / 13.0
"""epsilon of w0 = 1 + epsilon / s^2 (Sommeijer et al.'s choice: the
amplification stays below about 1 - epsilon / 3 inside the interval)."""

REAL_FRACTION = 0.9
"""A stiff real mode's lambda h stays within this fraction of the
stability interval (``interval``)."""

MAX_STAGES = 64
"""The most stages ``schedule`` gives a step (L_64 = 2.7e3)."""


def _chebyshev(s: int, x):
    """T_j(x), T_j'(x), T_j''(x) for j = 0..s (their recurrences)."""
    T, dT, ddT = [1.0, x], [0.0, 1.0], [0.0, 0.0]
    for j in range(2, s + 1):
        T.append(2 * x * T[j - 1] - T[j - 2])
        dT.append(2 * T[j - 1] + 2 * x * dT[j - 1] - dT[j - 2])
        ddT.append(4 * dT[j - 1] + 2 * x * ddT[j - 1] - ddT[j - 2])
    return T, dT, ddT


@functools.lru_cache(maxsize=None)
def _at_w0(s: int) -> tuple:
    """(w0, w1, b_s, T, dT, ddT) of the s-stage scheme, the polynomials
    at w0 for j = 0..s."""
    w0 = 1.0 + DAMPING / s ** 2
    T, dT, ddT = _chebyshev(s, w0)
    return w0, dT[s] / ddT[s], ddT[s] / dT[s] ** 2, T, dT, ddT


def _stages_within(substeps: int, max_evaluations: int) -> range:
    """The stage counts a step of ``substeps`` may take within
    ``max_evaluations``."""
    return range(2, min(MAX_STAGES, max_evaluations // substeps) + 1)


@functools.lru_cache(maxsize=None)
def coefficients(s: int) -> tuple:
    """(stages, c, beta) of the s-stage scheme (s >= 2): stages[j - 1] =
    (1 - mu_j - nu_j, mu_j, nu_j, mu~_j, gamma~_j) for j = 1..s (j = 1:
    only mu~_1), c the stages' times in units of h (c_s = 1) and beta
    its real stability interval's length."""
    if not isinstance(s, int) or s < 2:
        raise ValueError(f"s = {s!r} is invalid: an RKC step has >= 2 "
                         "stages")
    w0, w1, _, T, dT, ddT = _at_w0(s)
    b = [0.0] * (s + 1)
    for j in range(2, s + 1):
        b[j] = ddT[j] / dT[j] ** 2
    b[0] = b[1] = b[2]
    a = [1.0 - b[j] * T[j] for j in range(s + 1)]
    c = [0.0] * (s + 1)
    for j in range(2, s + 1):
        c[j] = dT[s] * ddT[j] / (ddT[s] * dT[j])
    c[1] = c[2] / dT[2]
    stages = [(0.0, 0.0, 0.0, b[1] * w1, 0.0)]
    for j in range(2, s + 1):
        mu = 2.0 * b[j] * w0 / b[j - 1]
        nu = -b[j] / b[j - 2]
        mu_tilde = 2.0 * b[j] * w1 / b[j - 1]
        stages.append((1.0 - mu - nu, mu, nu, mu_tilde,
                       -a[j - 1] * mu_tilde))
    return tuple(stages), tuple(c), (1.0 + w0) * ddT[s] / dT[s]


@functools.lru_cache(maxsize=None)
def interval(s: int) -> float:
    """L_s: |R_s(z)| <= 1 on the real [-L_s, 0] and not beyond (the
    module docstring): L_s = (w0 - x) / w1, x < -1 the argument at which
    R_s reaches (-1)^s, T_s(x) = (-1)^s cosh(s arccosh(-x))."""
    coefficients(s)                          # checks s
    w0, w1, b_s, T, _, _ = _at_w0(s)
    size = T[s] if s % 2 == 0 else 2.0 / b_s - T[s]
    return (w0 + math.cosh(math.acosh(size) / s)) / w1


def amplification(s: int, z: complex) -> complex:
    """R_s(z) = a_s + b_s T_s(w0 + w1 z): one step's factor on y' =
    lambda y, z = lambda h."""
    w0, w1, b_s, T, _, _ = _at_w0(s)
    return 1.0 - b_s * T[s] + b_s * _chebyshev(s, w0 + w1 * z)[0][s]


def step(law, x: list, t, h, s: int) -> list:
    """One s-stage step of y' = law(y, t) from (t, x) over h (lists of
    any scalar type: the arithmetic only)."""
    stages, c, _ = coefficients(s)
    f0 = law(x, t)
    mu_1 = stages[0][3] * h
    before, last = x, [a + mu_1 * b for a, b in zip(x, f0)]
    for j in range(2, s + 1):
        k0, mu, nu, mu_tilde, gamma = stages[j - 1]
        f = law(last, t + c[j - 1] * h)
        mu_h, gamma_h = mu_tilde * h, gamma * h
        before, last = last, [
            k0 * y0 + mu * y1 + nu * y2 + mu_h * fj + gamma_h * fz
            for y0, y1, y2, fj, fz in zip(x, last, before, f, f0)]
    return last


def schedule(real_rate: float, modes, period: float,
             max_evaluations: int = MAX_STAGES):
    """(substeps, stages): the fewest evaluations (substeps x stages)
    that step a system over ``period`` stably, its real modes' rates at
    most ``real_rate`` (1/s: within ``REAL_FRACTION`` of ``interval`` at
    h = period / substeps) and each of ``modes`` (complex eigenvalues,
    1/s) of amplification at most 1; None if more than
    ``max_evaluations`` would be needed."""
    if not (real_rate >= 0 and math.isfinite(real_rate)):
        raise ValueError(f"real_rate = {real_rate!r} is invalid: must be "
                         "finite and >= 0")
    best = None
    for substeps in range(1, max_evaluations // 2 + 1):
        h = period / substeps
        for s in _stages_within(substeps, max_evaluations):
            if real_rate * h <= REAL_FRACTION * interval(s) and all(
                    abs(amplification(s, m * h)) <= 1.0 for m in modes):
                if best is None or substeps * s < best[0] * best[1]:
                    best = (substeps, s)
                break
        if best is not None and substeps * 2 >= best[0] * best[1]:
            break
    return best


def largest_rate(period: float, max_evaluations: int = MAX_STAGES) -> float:
    """1/s: the fastest real mode ``schedule`` steps over ``period`` in
    at most ``max_evaluations``."""
    return max(substeps * REAL_FRACTION * interval(s) / period
               for substeps in range(1, max_evaluations // 2 + 1)
               for s in _stages_within(substeps, max_evaluations))
