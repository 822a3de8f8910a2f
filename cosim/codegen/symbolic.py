"""Symbolic tracing of block equations, for code generation.

A block's equations are plain Python written against a math namespace ``m``. Called with
``SYMBOLIC_MATH`` and symbols for time, state, inputs and numeric parameters, the same
functions build expression graphs (``Expr``) instead of numbers. Emitters (generated
Python for the fast master loop, C for FMU export and compiled runs) walk those graphs;
Python and generated code therefore come from one source and cannot drift apart.

Constant sub-expressions are folded as they are built, so zero coefficients of a linear
block vanish. Python control flow on a traced value (``if x > 0``) is an error: write it
with ``m.where``, ``m.sgn``, ``m.sat`` or ``m.clip``.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, Callable, Iterable, Sequence

from cosim.core.errors import TracingError
from cosim.core.mathops import MATH_CONSTANTS, MATH_FUNCTIONS, MathFunction


class Expr:
    """A node of an expression graph: an operation and its arguments.

    ``op`` is ``const`` (``value`` a float), ``sym`` (``value`` a ``Symbol``), an
    arithmetic operator (``add``, ``sub``, ``mul``, ``div``, ``neg``, ``pow``) or a
    function name of the math namespace (``sin``, ``sat``, ``where``, ...).
    """

    __slots__ = ("op", "args", "value", "_key")

    def __init__(self, op: str, args: tuple = (), value: Any = None):
        self.op = op
        self.args = args
        self.value = value
        self._key = None

    @property
    def key(self) -> tuple:
        """Structural identity: equal keys mean the same expression."""
        if self._key is None:
            if self.op == "const":
                self._key = ("const", self.value)
            elif self.op == "sym":
                self._key = ("sym", self.value)
            else:
                self._key = (self.op,) + tuple(a.key for a in self.args)
        return self._key

    # -- arithmetic (with constant folding) -----------------------------------------------
    def __add__(self, other): return _binary("add", self, other)
    def __radd__(self, other): return _binary("add", other, self)
    def __sub__(self, other): return _binary("sub", self, other)
    def __rsub__(self, other): return _binary("sub", other, self)
    def __mul__(self, other): return _binary("mul", self, other)
    def __rmul__(self, other): return _binary("mul", other, self)
    def __truediv__(self, other): return _binary("div", self, other)
    def __rtruediv__(self, other): return _binary("div", other, self)
    def __pow__(self, other): return _binary("pow", self, other)
    def __neg__(self): return constant(-self.value) if self.op == "const" else Expr("neg", (self,))
    def __pos__(self): return self

    def __bool__(self):
        raise TracingError("a block's equations branch on a signal value; write the branch "
                           "with m.where, m.sgn, m.sat or m.clip so it can be generated")

    __lt__ = __le__ = __gt__ = __ge__ = lambda self, other: self.__bool__()
    # == on a signal (``if d[0] == 1.0``) would be identity, silently False: an error too
    __eq__ = __ne__ = lambda self, other: self.__bool__()
    __hash__ = object.__hash__

    def __float__(self):
        if self.op == "const":
            return self.value
        raise TracingError("a traced signal was converted to a float")

    def __repr__(self) -> str:
        if self.op == "const":
            return repr(self.value)
        if self.op == "sym":
            return str(self.value)
        return f"{self.op}({', '.join(map(repr, self.args))})"


@dataclass(frozen=True)
class Symbol:
    """A leaf: ``kind`` is ``time``, ``state``, ``input`` or ``param``.

    ``index`` locates it: () for time, (i,) for a state, (port, i) for an input,
    (name,) or (name, i) for a parameter.
    """

    kind: str
    index: tuple = ()

    def __str__(self) -> str:
        return self.kind + "".join(f"[{i}]" for i in self.index)


def constant(value: float) -> Expr:
    """A constant expression."""
    return Expr("const", value=float(value))


def symbol(kind: str, *index) -> Expr:
    """A leaf expression standing for a time, state, input or parameter."""
    return Expr("sym", value=Symbol(kind, tuple(index)))


def as_expr(value: Any) -> Expr:
    """A number or an expression, as an expression."""
    if isinstance(value, Expr):
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return constant(value)
    raise TracingError(f"cannot trace a value of type {type(value).__name__}")


_FOLD = {"add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b,
         "div": lambda a, b: a / b, "pow": lambda a, b: a ** b}


def _binary(op: str, left: Any, right: Any) -> Expr:
    a, b = as_expr(left), as_expr(right)
    if a.op == "const" and b.op == "const" and not (op == "div" and b.value == 0.0):
        return constant(_FOLD[op](a.value, b.value))
    if op == "add":
        if _is(a, 0.0):
            return b
        if _is(b, 0.0):
            return a
    elif op == "sub":
        if _is(b, 0.0):
            return a
        if _is(a, 0.0):
            return -b
    elif op == "mul":
        if _is(a, 0.0) or _is(b, 0.0):
            return constant(0.0)
        if _is(a, 1.0):
            return b
        if _is(b, 1.0):
            return a
        if _is(a, -1.0):
            return -b
        if _is(b, -1.0):
            return -a
    elif op == "div" and _is(b, 1.0):
        return a
    return Expr(op, (a, b))


def _is(e: Expr, value: float) -> bool:
    return e.op == "const" and e.value == value


def _function(function: MathFunction):
    """The traced version of one math function: an Expr node, or a constant folded by
    the function's own float implementation when every argument is constant."""
    name, arity = function.name, function.arity

    def apply(*args):
        if len(args) != arity:
            raise TracingError(f"m.{name} takes {arity} argument(s)")
        exprs = tuple(as_expr(a) for a in args)
        if all(e.op == "const" for e in exprs):
            return constant(function.evaluate(*(e.value for e in exprs)))
        return Expr(name, exprs)
    apply.__name__ = name
    return apply


class SymbolicMath:
    """The math namespace of ``cosim.core.mathops`` over expressions (from its table)."""

    def __init__(self):
        for function in MATH_FUNCTIONS:
            setattr(self, function.name, _function(function))
        for name, value in MATH_CONSTANTS.items():
            setattr(self, name, value)


SYMBOLIC_MATH = SymbolicMath()


# -- tracing a block ---------------------------------------------------------------------
@dataclass
class TracedBlock:
    """A block's equations as expressions of its symbols.

    ``outputs[port][i]`` and ``derivatives[i]`` are Exprs over Symbols ``time``,
    ``state`` (i,), ``input`` (port, i) and ``param`` (name[, i]); ``parameters`` maps
    each tunable parameter name to its value (a float or a list of floats).
    """

    block: Any
    outputs: list[list[Expr]]
    derivatives: list[Expr]
    parameters: dict[str, Any]


def tunable_parameters(block) -> dict[str, Any]:
    """Numeric, non-structural parameters of a block: those an FMU can expose."""
    result = {}
    for spec in block.params:
        value = getattr(block.p, spec.name)
        if spec.structural or value is None or spec.kind not in ("float", "vector"):
            continue
        result[spec.name] = value
    return result


def trace_block(block, parameters_as_symbols: bool = True) -> TracedBlock:
    """Trace ``block``'s outputs and derivatives into expressions.

    With ``parameters_as_symbols`` False, parameters are folded in as numbers. A hybrid
    block (``cosim.core.hybrid``) is traced whole, with its discrete state, update, zero
    crossings and events, by ``cosim.codegen.hybrid_tracing.trace_equations``.
    """
    if block.is_hybrid:
        raise TracingError(f"block '{block.name}' ({block.type_name}) is hybrid: its "
                           f"equations are traced by hybrid_tracing.trace_equations")
    if block.self_stepping:
        raise TracingError(f"block '{block.name}' steps itself (an FMU) and has no "
                           f"equations to generate")
    if getattr(block, "is_hybrid", False):
        raise TracingError(f"block '{block.name}' ({block.type_name}) is hybrid (discrete "
                           f"state, zero crossings or time events), which only the "
                           f"interpreted engine runs yet: its update, zero_crossings and "
                           f"on_event are not traced (no generated, compiled or exported "
                           f"code for it)")
    tunable = tunable_parameters(block)
    saved = block.p
    values = dict(vars(saved))
    if parameters_as_symbols:
        for name, value in tunable.items():
            values[name] = ([symbol("param", name, i) for i in range(len(value))]
                            if isinstance(value, list) else symbol("param", name))
    t = symbol("time")
    x = [symbol("state", i) for i in range(block.state_size)]
    u = [[symbol("input", port, i) for i in range(p.size)]
         for port, p in enumerate(block.input_ports)]
    block.p = SimpleNamespace(**values)
    try:
        outputs = [[as_expr(v) for v in port]
                   for port in block.outputs(SYMBOLIC_MATH, t, x, u)]
        derivatives = [as_expr(v) for v in block.derivatives(SYMBOLIC_MATH, t, x, u)] \
            if block.state_size else []
    except TracingError as error:
        raise TracingError(f"block '{block.name}' ({block.type_name}): {error.message}") from None
    except TypeError as error:     # e.g. builtin abs() or a numpy function on a signal
        raise TracingError(f"block '{block.name}' ({block.type_name}): its equations apply "
                           f"something other than arithmetic and the m.* namespace to a "
                           f"signal ({error}); write it with m.abs, m.sin, ...") from None
    finally:
        block.p = saved
    return TracedBlock(block, outputs, derivatives, tunable)


def substitute(expr: Expr, mapping: dict[Symbol, Expr], memo: dict | None = None) -> Expr:
    """Replace symbols by expressions (re-folding constants)."""
    memo = {} if memo is None else memo
    cached = memo.get(id(expr))
    if cached is not None:
        return cached
    if expr.op == "sym":
        result = mapping.get(expr.value, expr)
    elif expr.op == "const":
        result = expr
    else:
        args = [substitute(a, mapping, memo) for a in expr.args]
        if expr.op in _FOLD:
            result = _binary(expr.op, *args)
        elif expr.op == "neg":
            result = -args[0]
        else:
            result = getattr(SYMBOLIC_MATH, expr.op)(*args)
    memo[id(expr)] = result
    return result


_EVALUATE = {function.name: function.evaluate for function in MATH_FUNCTIONS}


class NotFolded(ValueError):
    """``float_function``: the expression would not fold to one constant."""


_PYTHON_INFIX = {"add": "+", "sub": "-", "mul": "*", "div": "/", "pow": "**"}


def float_function(expr: Expr, kind: str = "p") -> Callable[[Sequence[float]], float]:
    """A Python function of a vector ``v`` giving the constant that
    ``substitute(expr, {Symbol(kind, (k,)): constant(v[k]), ...})`` folds to, computed
    on floats by the same operations (``_FOLD``'s, negation, each math function's
    ``evaluate``; a function's or power's result made a float as ``constant`` does),
    without building expressions: written once, called per case. The function raises
    NotFolded where ``substitute`` would leave an expression (a division by zero);
    ``float_function`` raises it for a symbol not of ``kind``."""
    lines: list[str] = []
    names: dict[int, str] = {}
    calls: dict[str, Callable] = {}

    def name_of(e: Expr) -> str:
        if id(e) in names:
            return names[id(e)]
        if e.op == "const":
            text = repr(float(e.value))
            return f"float('{text}')" if "inf" in text or "nan" in text else f"({text})"
        if e.op == "sym":
            if e.value.kind != kind or len(e.value.index) != 1 \
                    or not isinstance(e.value.index[0], int):
                raise NotFolded(f"no value for {e.value}")
            return f"float(v[{e.value.index[0]}])"
        args = [name_of(a) for a in e.args]
        target = f"t{len(names)}"
        if e.op in _PYTHON_INFIX:
            value = f"{args[0]} {_PYTHON_INFIX[e.op]} {args[1]}"
            if e.op == "div":
                lines.append(f"    if {args[1]} == 0.0: raise NotFolded('a division by zero')")
            elif e.op == "pow":
                value = f"float({value})"
        elif e.op == "neg":
            value = f"-{args[0]}"
        else:
            if e.op not in _EVALUATE:
                raise NotFolded(f"no float function {e.op}")
            calls[f"f_{e.op}"] = _EVALUATE[e.op]
            value = f"float(f_{e.op}({', '.join(args)}))"
        lines.append(f"    {target} = {value}")
        names[id(e)] = target
        return target

    result = name_of(expr)
    source = "\n".join(["def folded(v):", *lines, f"    return {result}"])
    scope = {"NotFolded": NotFolded, "float": float, **calls}
    exec(compile(source, "<float_function>", "exec"), scope)     # noqa: S102 (our text)
    return scope["folded"]


def nodes_in_order(roots: Iterable[Expr]) -> list[Expr]:
    """Every distinct non-leaf node under ``roots``, each after its arguments.

    Nodes with equal structure are listed once (common sub-expressions).
    """
    seen: set = set()
    order: list[Expr] = []

    def visit(e: Expr) -> None:
        stack = [(e, False)]
        while stack:
            node, expanded = stack.pop()
            if node.op in ("const", "sym") or (not expanded and node.key in seen):
                continue
            if expanded:
                if node.key not in seen:
                    seen.add(node.key)
                    order.append(node)
                continue
            stack.append((node, True))
            for arg in reversed(node.args):
                stack.append((arg, False))

    for root in roots:
        visit(root)
    return order


def symbols_in(roots: Iterable[Expr]) -> set[Symbol]:
    """Every Symbol under ``roots``."""
    found: set[Symbol] = set()
    stack = list(roots)
    seen: set[int] = set()
    while stack:
        e = stack.pop()
        if id(e) in seen:
            continue
        seen.add(id(e))
        if e.op == "sym":
            found.add(e.value)
        stack.extend(e.args)
    return found
