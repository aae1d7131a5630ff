"""Arithmetic that works on every scalar type of Drake's systems (float,
AutoDiffXd, symbolic Expression), for laws written once and used by
LeafSystems, symbolic systems and numpy alike."""

import math

import pydrake.math
from pydrake.symbolic import (Expression, Formula, Variable, if_then_else,
                              max as sym_max, min as sym_min)


def value_of(x) -> float:
    """The number of a float, AutoDiffXd or constant Expression."""
    if isinstance(x, Expression):
        return x.Evaluate()
    return x.value() if hasattr(x, "value") else float(x)


def clamp(x, low, high):
    """min(max(x, low), high) for float, AutoDiffXd and Expression."""
    if isinstance(x, Expression):
        return sym_min(sym_max(x, low), high)
    return min(max(x, low), high)


def symbolic_function(input, output, parameter=(), time=None):
    """A stateless ``SymbolicVectorSystem`` y = f(t, u, p) (Drake's C++:
    no Python per evaluation; float, AutoDiffXd, Expression). It carries
    one constant state, z' = 0: a stateless SymbolicVectorSystem in a
    diagram with continuous states fails when the diagram's derivatives
    are evaluated (its DoCalcTimeDerivatives requires dynamics), and a
    constant state costs the integrator nothing (its error is zero)."""
    from pydrake.symbolic import Variable
    from pydrake.systems.primitives import SymbolicVectorSystem

    return SymbolicVectorSystem(time=time, state=[Variable("unused")],
                                input=list(input), parameter=list(parameter),
                                dynamics=[0.0 * Variable("unused")],
                                output=list(output))


# Functions of one law for every scalar type: floats take Python's math
# (a law's float path is its hot path), AutoDiffXd and Expression take
# pydrake's overloads.

_SYMBOLIC = (Expression, Variable)


def smax(a, b):
    """max(a, b): symbolic for an Expression, else the larger (its
    derivative, for AutoDiffXd)."""
    if isinstance(a, _SYMBOLIC) or isinstance(b, _SYMBOLIC):
        return sym_max(a, b)
    return a if a >= b else b


def smin(a, b):
    if isinstance(a, _SYMBOLIC) or isinstance(b, _SYMBOLIC):
        return sym_min(a, b)
    return a if a <= b else b


def select(condition, if_true, if_false):
    """if_true where ``condition`` holds, else if_false (a symbolic
    if_then_else for a Formula)."""
    if isinstance(condition, Formula):
        return if_then_else(condition, if_true, if_false)
    return if_true if condition else if_false


def tanh(x):
    return math.tanh(x) if type(x) is float else pydrake.math.tanh(x)


def sqrt(x):
    return math.sqrt(x) if type(x) is float else pydrake.math.sqrt(x)


def spow(x, y):
    """x ** y; an AutoDiffXd exponent (a parameter's) through exp and
    log (pydrake's pow takes a float exponent only)."""
    if type(x) is float and type(y) is float:
        return x ** y
    if isinstance(x, _SYMBOLIC) or isinstance(y, _SYMBOLIC):
        return pydrake.math.pow(x, y)
    if type(y) is float:
        return pydrake.math.pow(x, y)
    return pydrake.math.exp(y * pydrake.math.log(x))


def sabs(x):
    return abs(x) if type(x) is float else pydrake.math.abs(x)
