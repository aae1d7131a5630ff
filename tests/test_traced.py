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
