"""Arithmetic that works on every scalar type of Drake's systems (float,
AutoDiffXd, symbolic Expression), for laws written once and used by
LeafSystems, symbolic systems and numpy alike."""

import contextlib
import inspect
import math
import sys

import pydrake.math
import pydrake.common.cpp_template as _cpp_template
import pydrake.systems.scalar_conversion as _scalar_conversion
from pydrake.systems.scalar_conversion import TemplateSystem
from pydrake.symbolic import (Expression, Formula, Variable, if_then_else,
                              max as sym_max, min as sym_min)

from lift_drake import traced
from lift_drake.traced import Traced


def value_of(x) -> float:
    """The number of a float, AutoDiffXd or constant Expression."""
    if type(x) is float:
        return x
    if isinstance(x, Expression):
        return x.Evaluate()
    if isinstance(x, Traced):
        x._value()
    return x.value() if hasattr(x, "value") else float(x)


def clamp(x, low, high):
    """min(max(x, low), high) for float, AutoDiffXd and Expression."""
    if type(x) is float:
        return min(max(x, low), high)
    if isinstance(x, Expression):
        return sym_min(sym_max(x, low), high)
    if isinstance(x, Traced):
        return traced.call("min(max({0}, {1}), {2})", x, low, high)
    return min(max(x, low), high)


def _module_from_stack(frame=2):
    """pydrake's ``_get_module_from_stack`` (the module whose code is
    ``frame`` calls up), read from the frame's globals instead of through
    ``inspect.stack()``, which reads the source of every frame on the
    stack and searched ``sys.modules`` for each: 0.1-0.2 s a call, six
    calls a template system defined, 0.6 s of a command line's start
    (measured with cProfile). The same module is returned; a frame whose
    module is not in ``sys.modules`` is looked up as pydrake does."""
    caller = sys._getframe(frame)
    module = sys.modules.get(caller.f_globals.get("__name__"))
    return module if module is not None else inspect.getmodule(caller)


def template_system(name: str):
    """``TemplateSystem.define(name)``, the decorator of a LeafSystem that
    converts between float, AutoDiffXd and Expression, with pydrake's
    stack walk replaced by ``_module_from_stack`` (in pydrake's two modules
    that call it, once: it returns what theirs would)."""
    for module in (_cpp_template, _scalar_conversion):
        if hasattr(module, "_get_module_from_stack"):
            module._get_module_from_stack = _module_from_stack
    return TemplateSystem.define(name, scope=_module_from_stack(2))


_PERIOD = [None]


@contextlib.contextmanager
def stateless_laws(time_step: float | None):
    """Within it (``time_step`` > 0: a diagram stepped at that period, with
    no continuous state, the SAP plant's), ``symbolic_function`` builds its
    systems without the constant state, which would make the simulator
    integrate between the plant's steps (B1: 44 us a step more, 30 %), and
    the systems with a state of their own (the tracking controller's
    integrator) step it at ``time_step`` (``discrete_period``); None: as
    in a continuous diagram. ``build_diagram`` builds the controller and
    the drive this way first, and again without when they turn out to
    have continuous states."""
    previous = _PERIOD[0]
    _PERIOD[0] = time_step
    try:
        yield
    finally:
        _PERIOD[0] = previous


def laws_are_stateless() -> bool:
    """Whether ``symbolic_function`` builds stateless systems here (within
    ``stateless_laws``): the diagram being built has no continuous state."""
    return _PERIOD[0] is not None


def discrete_period() -> float:
    """The period at which a system built here steps its state (within
    ``stateless_laws``), 0 for continuous time."""
    return _PERIOD[0] or 0.0


class SteppedOrContinuousState:
    """For a LeafSystem whose state is continuous, or (``time_step`` > 0)
    a discrete state stepped beside a discrete model (the SAP plant): the
    state declared, read and written one way for both."""

    def declare_state(self, size: int, time_step: float, update,
                      offset: float = 0.0):
        """Declares the state (``update(context, discrete_state)`` every
        ``time_step`` from ``offset`` if discrete); returns its ticket."""
        self.time_step = time_step
        if time_step > 0:
            self.DeclareDiscreteState(size)
            self.DeclarePeriodicDiscreteUpdateEvent(time_step, offset,
                                                    update)
            return self.xd_ticket()
        self.DeclareContinuousState(size)
        return self.xc_ticket()

    def state_vector(self, context):
        """The state in ``context`` (the system's own)."""
        if self.time_step > 0:
            return context.get_discrete_state_vector()
        return context.get_continuous_state_vector()

    def set_state(self, context, values) -> None:
        """Writes the state into ``context`` (the system's own)."""
        if self.time_step > 0:
            context.SetDiscreteState(values)
        else:
            context.SetContinuousState(values)


def symbolic_function(input, output, parameter=(), time=None):
    """A ``SymbolicVectorSystem`` y = f(t, u, p) (Drake's C++:
    no Python per evaluation; float, AutoDiffXd, Expression), its
    parameters p numeric parameters of the context. It carries one
    constant state, z' = 0, except within ``stateless_laws``: a
    SymbolicVectorSystem without state in a diagram with continuous states
    fails when the diagram's derivatives are evaluated (its
    DoCalcTimeDerivatives requires dynamics), and a constant state costs an
    integrator nothing (its error is zero)."""
    from pydrake.systems.primitives import SymbolicVectorSystem

    if laws_are_stateless():
        return SymbolicVectorSystem(time=time, input=list(input),
                                    parameter=list(parameter),
                                    output=list(output))
    unused = Variable("unused")
    return SymbolicVectorSystem(time=time, state=[unused],
                                input=list(input), parameter=list(parameter),
                                dynamics=[0.0 * unused],
                                output=list(output))


# Functions of one law for every scalar type: floats take Python's math
# (a law's float path is its hot path), AutoDiffXd and Expression take
# pydrake's overloads, and a law being written out as Python for floats
# (``lift_drake.traced``) records the float path's operation.

_SYMBOLIC = (Expression, Variable)
_SPECIAL = (Expression, Variable, Traced)
# Each function tests for two floats first: isinstance against pybind11's
# classes costs about 0.3 us a class (their metaclass's instance check),
# several times the float path's arithmetic.


def smax(a, b):
    """max(a, b): symbolic for an Expression, else the larger (its
    derivative, for AutoDiffXd)."""
    if type(a) is float and type(b) is float:
        return a if a >= b else b
    if isinstance(a, _SPECIAL) or isinstance(b, _SPECIAL):
        if traced.traced(a, b):
            return traced.call("({0} if {0} >= {1} else {1})", a, b)
        return sym_max(a, b)
    return a if a >= b else b


def smin(a, b):
    if type(a) is float and type(b) is float:
        return a if a <= b else b
    if isinstance(a, _SPECIAL) or isinstance(b, _SPECIAL):
        if traced.traced(a, b):
            return traced.call("({0} if {0} <= {1} else {1})", a, b)
        return sym_min(a, b)
    return a if a <= b else b


def select(condition, if_true, if_false):
    """if_true where ``condition`` holds, else if_false (a symbolic
    if_then_else for a Formula)."""
    if type(condition) is bool:
        return if_true if condition else if_false
    if isinstance(condition, Formula):
        return if_then_else(condition, if_true, if_false)
    if isinstance(condition, Traced):
        return traced.call("({1} if {0} else {2})", condition, if_true,
                           if_false)
    return if_true if condition else if_false


def tanh(x):
    if type(x) is float:
        return math.tanh(x)
    if isinstance(x, Traced):
        return traced.call("_tanh({0})", x)
    return pydrake.math.tanh(x)


def sqrt(x):
    if type(x) is float:
        return math.sqrt(x)
    if isinstance(x, Traced):
        return traced.call("_sqrt({0})", x)
    return pydrake.math.sqrt(x)


def spow(x, y):
    """x ** y; an AutoDiffXd exponent (a parameter's) through exp and
    log (pydrake's pow takes a float exponent only)."""
    if type(x) is float and type(y) is float:
        return x ** y
    if traced.traced(x, y):
        return x ** y
    if isinstance(x, _SYMBOLIC) or isinstance(y, _SYMBOLIC):
        return pydrake.math.pow(x, y)
    if type(y) is float:
        return pydrake.math.pow(x, y)
    return pydrake.math.exp(y * pydrake.math.log(x))


def sabs(x):
    return abs(x) if type(x) in (float, Traced) else pydrake.math.abs(x)
