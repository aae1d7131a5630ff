"""A law written once for every scalar type (``lift_drake.scalars``),
written out as straight-line Python for floats: its float path without
the dispatch on scalar types, the dictionaries and the branches on the
law's structure, each operation once.

``write_out(name, law, arguments)`` calls ``law`` on ``Traced`` arguments:
every arithmetic operation, comparison and function of ``scalars`` (smax,
smin, select, tanh, sqrt, spow, sabs) they meet appends one line to a tape,
in the order the law makes them, with the same operands. The lines the
outputs do not need are dropped, an operation met again on the same
operands is made once (the hydraulic law reads some parameters' sums at
every stage of a step), a value read once is written into the
expression that reads it (Python's cost is per operation and per
variable), and the rest compiled into one Python function of floats.
That function makes the law's own floating-point operations on the same
operands, so its results equal the law's on floats bit for bit.

``write_out(..., arrays=True)`` writes the same law for numpy arrays, each
value a sample's (a recording's samples at once: the choices as
``np.where``), and ``write_out_expressions`` does the same for Drake's
symbolic expressions (a ``SymbolicVectorSystem``'s laws).

A law whose Python branches on a traced value (``if x > 0``, ``float(x)``)
cannot be written out: the tape raises ``TypeError`` there. Branches on
the law's structure (which nodes exist) and on arguments passed as plain
numbers (``static`` values, fixed in the function written out) are taken
at tracing time. Both branches of a ``select`` are evaluated, as they are
on floats (they are the arguments of a call).
"""

import collections
import math
import re

import numpy as np

_NAMESPACE = {"_tanh": math.tanh, "_sqrt": math.sqrt, "_float": float}


def _clamp(x, low, high):
    """min(max(x, low), high) elementwise, Python's choices among equal
    values (max keeps x unless low > x, min that unless high < it)."""
    larger = np.where(low > x, low, x)
    return np.where(high < larger, high, larger)


_ARRAY_NAMESPACE = {"_tanh": np.tanh, "_sqrt": np.sqrt, "_float": float,
                    "_where": np.where, "_clamp": _clamp}
_ARRAY_TEMPLATES = {
    "({0} if {0} >= {1} else {1})": "_where({0} >= {1}, {0}, {1})",
    "({0} if {0} <= {1} else {1})": "_where({0} <= {1}, {0}, {1})",
    "({1} if {0} else {2})": "_where({0}, {1}, {2})",
    "min(max({0}, {1}), {2})": "_clamp({0}, {1}, {2})"}
"""The float lines' choices, elementwise on numpy arrays (``write_out``'s
``arrays``): the same values chosen, both sides computed as before."""


class _Tape:
    """The lines written so far: (name, code, names it reads); a code met
    again is the value it computed (the same operation on the same
    operands: the same float, so computed once)."""

    def __init__(self, arrays: bool = False):
        self.lines = []
        self._named = {}
        self._templates = _ARRAY_TEMPLATES if arrays else {}

    def new(self, template: str, *operands) -> "Traced":
        template = self._templates.get(template, template)
        code = template.format(*map(_code, operands))
        if code not in self._named:
            name = f"_t{len(self.lines)}"
            self.lines.append((name, code, [o.name for o in operands
                                            if isinstance(o, Traced)]))
            self._named[code] = Traced(self, name)
        return self._named[code]


def _code(x) -> str:
    if isinstance(x, Traced):
        return x.name
    if isinstance(x, bool):
        return repr(x)
    if isinstance(x, (int, float)):
        if not math.isfinite(x):
            return f"_float({str(float(x))!r})"
        return f"({x!r})" if x < 0 else repr(x)
    raise TypeError(f"a traced law met {type(x).__name__} {x!r}: only "
                    "floats, ints and traced values can be written out")


def _binary(symbol: str, reflected: bool = False):
    template = "{1} %s {0}" % symbol if reflected else "{0} %s {1}" % symbol

    def operation(self, other):
        if not isinstance(other, (Traced, int, float)):
            return NotImplemented
        return self.tape.new(template, self, other)
    return operation


class Traced:
    """A float the law computes, named on its tape."""

    __slots__ = ("tape", "name")

    def __init__(self, tape: _Tape, name: str):
        self.tape, self.name = tape, name

    __add__, __radd__ = _binary("+"), _binary("+", True)
    __sub__, __rsub__ = _binary("-"), _binary("-", True)
    __mul__, __rmul__ = _binary("*"), _binary("*", True)
    __truediv__, __rtruediv__ = _binary("/"), _binary("/", True)
    __pow__, __rpow__ = _binary("**"), _binary("**", True)
    __lt__, __le__ = _binary("<"), _binary("<=")
    __gt__, __ge__ = _binary(">"), _binary(">=")
    # Traced too, so that ``if x == y`` raises (at __bool__) instead of
    # comparing the tracers' identities.
    __eq__, __ne__ = _binary("=="), _binary("!=")
    __hash__ = None

    def __neg__(self):
        return self.tape.new("-{0}", self)

    def __abs__(self):
        return self.tape.new("abs({0})", self)

    def _value(self, *_):
        raise TypeError(
            "a traced law branches on, or converts, a value it computes: "
            "it cannot be written out (pass that value as a static number)")

    __bool__ = __float__ = __int__ = __index__ = _value


def traced(*values) -> bool:
    """Whether any of ``values`` is Traced."""
    return any(isinstance(v, Traced) for v in values)


def call(template: str, *operands) -> Traced:
    """The traced result of ``template`` (a Python expression of {0}, {1},
    ...; functions from the written-out namespace: _tanh, _sqrt) on
    ``operands``, at least one of them Traced."""
    tape = next(o.tape for o in operands if isinstance(o, Traced))
    return tape.new(template, *operands)


_NAME = re.compile(r"\b_t\d+\b")

MAX_NESTING = 30
"""The deepest expression ``_inlined`` writes (Python's parser allows
200 nested parentheses)."""


def _inlined(lines, returned: str) -> dict:
    """name -> code of ``lines`` (name, code, reads) in order, a value
    read once, by a later line that is not a conditional expression,
    written into that line instead of kept in a variable (Python's cost
    is per operation and per variable stored and loaded: half of a
    line's). The operations, their operands and so their results are the
    same; only where a value is computed moves, and the law's values have
    no side effects."""
    lines = list(lines)
    uses = collections.Counter(_NAME.findall(returned))
    for _, code, _ in lines:
        uses.update(_NAME.findall(code))
    written, depth = {}, {}
    for line_name, code, reads in lines:
        level = 0
        if " if " not in code:
            for read in set(reads):
                if uses[read] == 1 and read in written and \
                        depth[read] < MAX_NESTING:
                    inner = f"({written.pop(read)})"
                    code = re.sub(rf"\b{read}\b", lambda _: inner, code)
                    level = max(level, depth[read] + 1)
        written[line_name], depth[line_name] = code, level
    return written


def write_out(name: str, law, arguments, static=None, namespace=None,
              arrays: bool = False):
    """``law(*traced arguments)`` written out as a Python function of
    floats ``name(*arguments)`` that returns its outputs as a list.

    ``arguments``: (argument name, size) in order: size None for a number,
    an int for a sequence indexed 0..size-1, or a tuple of keys for a
    mapping the law reads by key (the function then takes a sequence in
    the keys' order). ``static``: argument name -> {key: number}, entries
    of a mapping fixed at these numbers instead of traced (the law may
    branch on them). ``namespace``: more names the lines may call (a
    ``call`` of a function of floats the law cannot be traced through,
    such as an iteration's). ``arrays``: a function of numpy arrays
    instead, every value a sample's (a recording's samples at once):
    numpy's functions and ``np.where`` for the choices, each sample's
    result the float function's (numpy's tanh may differ from Python's
    in the last bit); call it under ``np.errstate(all="ignore")``, as a
    choice computes both sides everywhere. The function's source is its
    ``source``."""
    tape = _Tape(arrays)
    static = static or {}
    params, values = [], []
    for argument, size in arguments:
        params.append(argument)
        if size is None:
            values.append(Traced(tape, argument))
        elif isinstance(size, int):
            values.append([tape.new(f"{argument}[{i}]")
                           for i in range(size)])
        else:
            fixed = static.get(argument, {})
            values.append({key: fixed[key] if key in fixed
                           else tape.new(f"{argument}[{i}]")
                           for i, key in enumerate(size)})
    outputs = list(law(*values))
    returned = ", ".join(map(_code, outputs))
    needed = {o.name for o in outputs if isinstance(o, Traced)}
    kept = []
    for line in reversed(tape.lines):
        if line[0] in needed:
            kept.append(line)
            needed.update(line[2])
    lines = _inlined(reversed(kept), returned)
    body = "\n".join(f"    {line_name} = {code}"
                     for line_name, code in lines.items()) or "    pass"
    source = (f"def {name}({', '.join(params)}):\n{body}\n"
              f"    return [{returned}]\n")
    namespace = {**(_ARRAY_NAMESPACE if arrays else _NAMESPACE),
                 **(namespace or {})}
    exec(compile(source, f"<written out: {name}>", "exec"), namespace)
    function = namespace[name]
    function.source = source
    return function


def _expression_kinds():
    """Drake's symbolic kinds -> the numpy function of the arrays'
    namespace that ``write_out_expressions`` calls for them."""
    from pydrake.symbolic import ExpressionKind as E

    return {E.Abs: "_np.abs", E.Exp: "_np.exp", E.Log: "_np.log",
            E.Sqrt: "_np.sqrt", E.Sin: "_np.sin", E.Cos: "_np.cos",
            E.Tan: "_np.tan", E.Asin: "_np.arcsin", E.Acos: "_np.arccos",
            E.Atan: "_np.arctan", E.Atan2: "_np.arctan2",
            E.Sinh: "_np.sinh", E.Cosh: "_np.cosh", E.Tanh: "_np.tanh",
            E.Min: "_np.minimum", E.Max: "_np.maximum",
            E.Ceil: "_np.ceil", E.Floor: "_np.floor", E.Pow: "_np.power"}


def write_out_expressions(name: str, expressions, variables):
    """Drake symbolic ``expressions`` written out as a Python function of
    numpy arrays ``name(x)`` -> their values as a list, x the values of
    ``variables`` in order (arrays of a recording's samples, or numbers):
    what a ``SymbolicVectorSystem`` of them evaluates at each sample, all
    samples at once (each node of the expressions once; an if-then-else
    is ``np.where``, both sides computed, so call it under
    ``np.errstate(all="ignore")``). Drake's evaluation and numpy's make
    the same operations but may round tanh, pow and the like differently
    in the last bit."""
    from pydrake.symbolic import Expression
    from pydrake.symbolic import ExpressionKind as E
    from pydrake.symbolic import FormulaKind as F

    calls = _expression_kinds()
    comparisons = {F.Eq: "==", F.Neq: "!=", F.Gt: ">", F.Geq: ">=",
                   F.Lt: "<", F.Leq: "<="}
    index = {v.get_id(): k for k, v in enumerate(variables)}
    lines, seen = [], {}

    def line(code: str) -> str:
        lines.append(f"    _e{len(lines)} = {code}")
        return f"_e{len(lines) - 1}"

    def formula(f) -> str:
        kind = f.get_kind()
        if kind in (F.True_, F.False_):
            return repr(kind == F.True_)
        _, args = f.Unapply()
        if kind in comparisons:
            return f"({emit(args[0])} {comparisons[kind]} {emit(args[1])})"
        if kind == F.Not:
            return f"_np.logical_not({formula(args[0])})"
        if kind in (F.And, F.Or):
            join = "_np.logical_and" if kind == F.And else "_np.logical_or"
            code = formula(args[0])
            for other in args[1:]:
                code = f"{join}({code}, {formula(other)})"
            return code
        raise TypeError(f"cannot write out the formula {f} ({kind})")

    def emit(e) -> str:
        if isinstance(e, (int, float)):
            return _code(float(e))
        if not isinstance(e, Expression):
            e = Expression(e)                  # a Variable
        key = e.to_string()       # (Expressions are not hashable)
        for other, code in seen.get(key, ()):
            if other.EqualTo(e):
                return code
        kind = e.get_kind()
        if kind == E.Constant:
            code = _code(float(e.Evaluate()))
        elif kind == E.Var:
            (variable,) = e.GetVariables()
            code = f"x[{index[variable.get_id()]}]"
        else:
            _, args = e.Unapply()
            if kind in (E.Add, E.Mul):
                # Drake's constant term (or factor) first; 0 (or 1) left
                # out.
                neutral = 0.0 if kind == E.Add else 1.0
                if args[0] == neutral and len(args) > 2:
                    args = args[1:]
                join = " + " if kind == E.Add else " * "
                code = line(join.join(emit(a) for a in args))
            elif kind == E.Div:
                code = line(f"{emit(args[0])} / {emit(args[1])}")
            elif kind == E.IfThenElse:
                code = line(f"_np.where({formula(args[0])}, "
                            f"{emit(args[1])}, {emit(args[2])})")
            elif kind in calls:
                code = line(f"{calls[kind]}("
                            + ", ".join(emit(a) for a in args) + ")")
            else:
                raise TypeError(f"cannot write out {e} ({kind})")
        seen.setdefault(key, []).append((e, code))
        return code

    returned = ", ".join(emit(e) for e in expressions)
    body = "\n".join(lines) or "    pass"
    source = f"def {name}(x):\n{body}\n    return [{returned}]\n"
    namespace = {"_np": np, "_float": float}
    exec(compile(source, f"<written out: {name}>", "exec"), namespace)
    function = namespace[name]
    function.source = source
    return function
