"""A safe parser for the ``expression`` block: arithmetic onto the math namespace.

The text is parsed by Python's ``ast`` (parsing only, never ``eval`` or ``compile`` to
code) and every node is checked against a short whitelist: numbers, names, ``+ - * / **``,
unary ``-``/``+``, and calls of the math namespace's functions (``cosim.core.mathops``) by
name with positional arguments. A name must be an input, a parameter of the block, ``t``
or a constant (``pi``, ``e``); anything else is an ``ExpressionError`` naming the position
(1-based column) in the text. The checked tree is then evaluated on any namespace ``m``:
floats when the master runs it, expressions when it is traced to Python or C.
"""
from __future__ import annotations

import ast
import math
from typing import Any, Callable, Mapping

from cosim.core.mathops import MATH_BY_NAME

#: the constants an expression may name besides the math namespace's own
CONSTANTS = {"pi": math.pi, "e": math.e}
_BINARY: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b, ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a ** b,
}
_UNARY: dict[type, Callable[[Any], Any]] = {ast.USub: lambda a: -a, ast.UAdd: lambda a: a}
_SYMBOLS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}


class ExpressionError(ValueError):
    """An expression the parser refuses; ``position`` is the 1-based column."""

    def __init__(self, problem: str, position: int, hint: str = ""):
        super().__init__(f"{problem} at position {position}" + (f" ({hint})" if hint else ""))
        self.problem, self.position, self.hint = problem, position, hint


def parse_expression(text: str, names: set[str]) -> ast.expr:
    """The checked syntax tree of ``text``; ``names``: the inputs and parameters it may use
    (besides ``t`` and the constants). ExpressionError if it is not a plain formula."""
    if not isinstance(text, str) or not text.strip():
        raise ExpressionError("an expression must be a non-empty string", 1)
    lead = len(text) - len(text.lstrip())
    try:
        tree = ast.parse(text.strip(), mode="eval").body
    except SyntaxError as error:
        raise ExpressionError(f"syntax error ({error.msg})", lead + (error.offset or 1)) \
            from None
    try:
        _check(tree, names | {"t"} | set(CONSTANTS))
    except ExpressionError as error:
        raise ExpressionError(error.problem, lead + error.position, error.hint) from None
    return tree


def _check(node: ast.AST, names: set[str]) -> None:
    position = getattr(node, "col_offset", 0) + 1
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ExpressionError(f"{node.value!r} is not a number", position)
    elif isinstance(node, ast.Name):
        if node.id not in names:
            known = ", ".join(sorted(names))
            raise ExpressionError(f"unknown name '{node.id}'", position,
                                  f"known: {known}; functions: {', '.join(MATH_BY_NAME)}")
    elif isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        _check(node.left, names)
        _check(node.right, names)
    elif isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        _check(node.operand, names)
    elif isinstance(node, ast.Call):
        _check_call(node, names, position)
    else:
        what = type(getattr(node, "op", node)).__name__
        raise ExpressionError(f"'{what}' is not allowed", position, "numbers, names, "
                              "+ - * / **, and functions of the math namespace only")


def _check_call(node: ast.Call, names: set[str], position: int) -> None:
    if not isinstance(node.func, ast.Name) or node.func.id not in MATH_BY_NAME:
        called = node.func.id if isinstance(node.func, ast.Name) else "this"
        raise ExpressionError(f"unknown function '{called}'", position,
                              f"functions: {', '.join(MATH_BY_NAME)}")
    if node.keywords:
        raise ExpressionError(f"{node.func.id}() takes positional arguments only", position)
    arity = MATH_BY_NAME[node.func.id].arity
    if len(node.args) != arity:
        raise ExpressionError(f"{node.func.id}() takes {arity} argument(s), got "
                              f"{len(node.args)}", position)
    for argument in node.args:
        _check(argument, names)


def evaluate(node: ast.expr, m, values: Mapping[str, Any]) -> Any:
    """The value of a checked tree on the math namespace ``m``, names read from ``values``
    (inputs, parameters and ``t``; the constants are added here)."""
    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.Name):
        return values[node.id] if node.id in values else CONSTANTS[node.id]
    if isinstance(node, ast.BinOp):
        return _BINARY[type(node.op)](evaluate(node.left, m, values),
                                      evaluate(node.right, m, values))
    if isinstance(node, ast.UnaryOp):
        return _UNARY[type(node.op)](evaluate(node.operand, m, values))
    call = node
    return getattr(m, call.func.id)(*(evaluate(a, m, values) for a in call.args))
