"""Derivatives of traced expressions, and expressions compiled into a Python function.

``derivative(expr, wrt)`` is d expr / d wrt by the chain rule over the operations of
``cosim.codegen.symbolic`` and the functions of the math table, folding constants as it
builds (so the derivative of a linear expression is its coefficient). Piecewise functions
(``abs``, ``min``, ``max``, ``sat``, ``sgn``, ``where``, ``clip``) are differentiated piece
by piece, with ``where`` choosing the piece: their derivative at a switching point is that
of one of the pieces; ``normal`` (a sample of a sequence) has derivative 0. The
algebraic-loop solver (``cosim.solvers.algebraic``) uses it for the Jacobian of a loop
whose blocks trace; ``jacobian_entries`` (the non-zero entries of d rows / d symbols) is the
one definition of a traced Jacobian that the analysis (``cosim.analysis.jacobians``) and the
exported FMUs' directional derivatives (``cosim.codegen.c_jacobian``) share.
"""
from __future__ import annotations

from typing import Callable, Sequence

from cosim.codegen.python_emitter import RUNTIME, Writer, emit
from cosim.codegen.symbolic import SYMBOLIC_MATH as M
from cosim.codegen.symbolic import Expr, Symbol, constant

ZERO, ONE = constant(0.0), constant(1.0)


def derivative(expr: Expr, wrt: Symbol, memo: dict | None = None) -> Expr:
    """d expr / d wrt; NotImplementedError for an operation without a rule."""
    memo = {} if memo is None else memo
    cached = memo.get(id(expr))
    if cached is not None:
        return cached
    if expr.op == "const":
        result = ZERO
    elif expr.op == "sym":
        result = ONE if expr.value == wrt else ZERO
    else:
        slopes = [derivative(a, wrt, memo) for a in expr.args]
        if all(s.op == "const" and s.value == 0.0 for s in slopes):
            result = ZERO
        else:
            result = _chain(expr, slopes)
    memo[id(expr)] = result
    return result


def _chain(expr: Expr, slopes: list[Expr]) -> Expr:
    """The derivative of one operation from its arguments' derivatives."""
    op, args = expr.op, expr.args
    a = args[0]
    da = slopes[0]
    if op == "neg":
        return -da
    if op in ("add", "sub", "mul", "div", "pow", "atan2", "min", "max"):
        b, db = args[1], slopes[1]
        if op == "add":
            return da + db
        if op == "sub":
            return da - db
        if op == "mul":
            return da * b + a * db
        if op == "div":
            return da / b - a * db / (b * b)
        if op == "pow":
            if b.op == "const":
                return b * a ** (b.value - 1.0) * da
            return expr * (db * M.log(a) + b * da / a)
        if op == "atan2":                       # atan2(y, x): (x dy - y dx) / (x^2 + y^2)
            return (b * da - a * db) / (a * a + b * b)
        if op == "min":                         # b where b < a, else a
            return M.where(a - b, db, da)
        return M.where(b - a, db, da)           # max: b where b > a, else a
    if op == "normal":                          # a sample: constant in (seed, k) between
        return ZERO                             # the whole numbers it is defined on
    rule = _UNARY.get(op)
    if rule is not None:
        return rule(a) * da
    if op == "where":
        return M.where(a, slopes[1], slopes[2])
    if op == "clip":                            # low below low, high above high, else x
        low, high = args[1], args[2]
        return M.where(low - a, slopes[1], M.where(a - high, slopes[2], da))
    raise NotImplementedError(f"no derivative rule for {op}")


#: d f(a) / d a of the one-argument functions
_UNARY: dict[str, Callable[[Expr], Expr]] = {
    "sin": lambda a: M.cos(a),
    "cos": lambda a: -M.sin(a),
    "tan": lambda a: 1.0 / (M.cos(a) * M.cos(a)),
    "exp": lambda a: M.exp(a),
    "log": lambda a: 1.0 / a,
    "sqrt": lambda a: 0.5 / M.sqrt(a),
    "asin": lambda a: 1.0 / M.sqrt(1.0 - a * a),
    "acos": lambda a: -1.0 / M.sqrt(1.0 - a * a),
    "atan": lambda a: 1.0 / (1.0 + a * a),
    "abs": lambda a: M.sgn(a),
    "sat": lambda a: M.where(1.0 - M.abs(a), ONE, ZERO),
    "sgn": lambda a: ZERO,
}


def is_zero(expr: Expr) -> bool:
    """Whether ``expr`` is the constant 0 (a derivative that folded away)."""
    return expr.op == "const" and expr.value == 0.0


def jacobian_entries(rows: Sequence[Expr], wrt: Sequence[Symbol]
                     ) -> list[tuple[int, int, Expr]]:
    """The non-zero entries ``(i, j, d rows[i] / d wrt[j])`` of the Jacobian of ``rows``
    with respect to the symbols ``wrt``, row by row; NotImplementedError for an operation
    without a derivative rule."""
    entries = []
    for i, expr in enumerate(rows):
        for j, symbol in enumerate(wrt):     # a memo holds derivatives by one symbol only
            slope = derivative(expr, symbol, {})
            if not is_zero(slope):
                entries.append((i, j, slope))
    return entries


def compile_expressions(roots: Sequence[Expr], arguments: Sequence[Symbol]
                        ) -> Callable[..., tuple]:
    """A Python function of the ``arguments`` (in order) returning the ``roots``' values.

    Written by the generated engine's emitter: one assignment per distinct node."""
    names = {symbol: f"a{k}" for k, symbol in enumerate(arguments)}
    parameters = list(names.values())
    if not roots:
        return lambda *values: ()
    writer = Writer()
    values = emit(writer, list(roots), names)
    writer.line(f"return ({', '.join(values)}{',' if len(values) == 1 else ''})")
    header = ", ".join(parameters + [f"{name}={name}" for name in RUNTIME])
    source = f"def evaluate({header}):\n" + "\n".join(writer.lines) + "\n"
    namespace = dict(RUNTIME)
    exec(compile(source, "<cosim derivative>", "exec"), namespace)
    return namespace["evaluate"]
