"""A law written out as Python for floats (``lift_drake.traced``): the
same operations as the law on floats, so equal results to the bit; unused
lines dropped; a branch on a traced value refused."""

import math
import random

import pytest

from lift_drake.scalars import (clamp, sabs, select, smax, smin, spow,
                                sqrt, tanh, value_of)
from lift_drake.traced import write_out


def law(x, y, P):
    """Every operation and function ``write_out`` records, reflected
    operands and negative literals among them."""
    a = 2.0 * x - y / 3.0 + 1 - P["k"] * x ** 2
    b = smax(a, -0.5) * smin(y, 0.25) + clamp(x, -1.0, 1.0)
    c = select(x >= y, tanh(a), sqrt(abs(b) + 1.0)) - (-2.0) ** 2
    d = spow(sabs(a) + 1.0, P["n"]) + 1.0 / (1.0 + y * y) + 2 ** y
    unused = math.pi * x                # not needed by the outputs
    scale = P["s"] if P["s"] > 0 else 1.0          # a static branch
    del unused
    return [a, b, c, d * scale, -d, 0.0 * x, 3.0]


ARGUMENTS = [("x", None), ("y", None), ("P", ("k", "n", "s"))]


@pytest.mark.parametrize("s", [0.0, 2.5])
def test_the_written_out_law_equals_the_law_to_the_bit(s):
    written = write_out("example", law, ARGUMENTS, {"P": {"s": s}})
    rng = random.Random(7)
    for _ in range(2000):
        x, y = rng.uniform(-3, 3), rng.uniform(-3, 3)
        P = {"k": rng.uniform(0, 2), "n": rng.uniform(0.1, 3), "s": s}
        assert written(x, y, [P["k"], P["n"], 0.0]) == law(x, y, P)


def test_only_the_lines_the_outputs_need_are_kept():
    written = write_out("example", law, ARGUMENTS, {"P": {"s": 1.0}})
    assert "3.141592653589793" not in written.source
    assert "P[2]" not in written.source          # static: not read


def test_a_branch_on_a_traced_value_is_refused():
    def branching(x):
        return [x if x > 0 else -x]

    with pytest.raises(TypeError, match="branches on"):
        write_out("branching", branching, [("x", None)])
    with pytest.raises(TypeError, match="branches on"):
        write_out("equal", lambda x: [1.0 if x == 0.0 else x],
                  [("x", None)])
    with pytest.raises(TypeError, match="branches on"):
        write_out("valued", lambda x: [value_of(x)], [("x", None)])
    with pytest.raises(TypeError, match="branches on"):
        write_out("converted", lambda x: [math.exp(x)], [("x", None)])


def test_a_sequence_argument_is_read_by_index():
    written = write_out("sum", lambda v: [v[0] + v[2]], [("v", 3)])
    assert written([1.0, 10.0, 100.0]) == [101.0]
    assert "v[1]" not in written.source


@pytest.mark.parametrize("s", [0.0, 2.5])
def test_the_law_written_out_for_arrays_gives_each_samples_value(s):
    """``arrays``: the same law on numpy arrays of 2000 samples at once
    equals the float function at each sample, but for numpy's tanh and
    pow, which may round differently from the C library's in the last
    bit (so 4 ulps of each output's largest: a few roundings of
    quantities of the outputs' size)."""
    import numpy as np

    written = write_out("example", law, ARGUMENTS, {"P": {"s": s}})
    arrays = write_out("example", law, ARGUMENTS, {"P": {"s": s}},
                       arrays=True)
    rng = np.random.default_rng(7)
    x, y = rng.uniform(-3, 3, 2000), rng.uniform(-3, 3, 2000)
    P = [0.7, 1.3, 0.0]
    with np.errstate(all="ignore"):
        got = [np.broadcast_to(v, x.shape) for v in arrays(x, y, P)]
    expected = np.array([written(a, b, P) for a, b in zip(x, y)])
    for k, column in enumerate(got):
        np.testing.assert_allclose(
            column, expected[:, k], rtol=0,
            atol=4 * np.finfo(float).eps * np.abs(expected[:, k]).max())


def test_drakes_expressions_written_out_for_arrays():
    """``write_out_expressions``: every kind of Drake expression and
    formula the drives' and controllers' laws use, on numpy arrays, gives
    Drake's own evaluation at each sample (to 4 ulps of each output's
    largest, as numpy and Drake round tanh, pow and the like each their
    own way); a shared subexpression is written once; an unsupported kind
    is refused."""
    import numpy as np
    from pydrake.symbolic import (Expression, Variable, abs as s_abs,
                                  atan2, cos, exp,
                                  if_then_else, log, logical_and,
                                  logical_not, logical_or, max as s_max,
                                  min as s_min, pow as s_pow, sin, sqrt,
                                  tanh as s_tanh)

    from lift_drake.traced import write_out_expressions

    x, y, z = (Variable(n) for n in "xyz")
    shared = s_tanh(x / y)
    expressions = [
        x + 2 * y * z - 3, x * y ** 2 / z, shared + s_abs(z),
        shared * sqrt(z * z + 1), s_pow(z * z + 1, 0.25) + exp(-x) + log(y),
        s_max(x, y) - s_min(x, z) + sin(x) * cos(y) + atan2(y, x),
        if_then_else(logical_and(x < y, logical_or(z >= 1.5,
                                                   logical_not(x > 1))),
                     x, 2 * y),
        y, 5.0 + 0 * x]
    written = write_out_expressions("example", expressions, [x, y, z])
    assert written.source.count("tanh") == 1
    rng = np.random.default_rng(3)
    X = rng.uniform(0.2, 2.0, (3, 500))
    with np.errstate(all="ignore"):
        got = written(list(X))
    for e, column in zip(expressions, got):
        if isinstance(e, Variable):
            e = Expression(e)
        expected = np.array([e.Evaluate({x: a, y: b, z: c})
                             for a, b, c in X.T])
        np.testing.assert_allclose(
            np.broadcast_to(column, expected.shape), expected, rtol=0,
            atol=4 * np.finfo(float).eps * np.abs(expected).max(),
            err_msg=str(e))
    from pydrake.symbolic import uninterpreted_function

    with pytest.raises(TypeError, match="cannot write out"):
        write_out_expressions("f", [uninterpreted_function("f", [x])], [x])
