"""Python source from expression graphs, for the generated engine's time loop.

``emit`` writes one assignment per distinct node (common sub-expressions computed once);
``inline`` writes one expression as text, fully parenthesised, for the element-wise
formulas of an integration method. The functions of the math namespace are called as
``_<name>`` and bound, from ``cosim.core.mathops``'s table, as locals of the generated
function (``RUNTIME``). Only traced expressions enter the source: no text from a diagram.
"""
from __future__ import annotations

import math

from cosim.codegen.symbolic import Expr, nodes_in_order
from cosim.core.errors import TracingError
from cosim.core.mathops import MATH_FUNCTIONS

#: names the generated code calls, bound as locals of the generated function
RUNTIME = {f"_{function.name}": function.evaluate for function in MATH_FUNCTIONS}
INFIX = {"add": "+", "sub": "-", "mul": "*", "div": "/", "pow": "**"}


class Writer:
    """Source lines with indentation, and fresh temporary names."""

    def __init__(self, indent: int = 1):
        self.lines: list[str] = []
        self.indent = indent
        self.count = 0

    def line(self, text: str) -> None:
        """Append one line at the current indentation."""
        self.lines.append("    " * self.indent + text)

    def temp(self, prefix: str = "v") -> str:
        """A fresh variable name."""
        self.count += 1
        return f"{prefix}{self.count}"


def literal(value: float) -> str:
    """Python source that evaluates to exactly ``value``."""
    if value != value or value in (math.inf, -math.inf):
        return f"float('{value}')"
    return repr(float(value))


def operand(e: Expr, names: dict) -> str:
    """The text standing for ``e``: a literal, a symbol's name, or a computed node's name."""
    if e.op == "const":
        return literal(e.value)
    if e.op == "sym":
        if e.value.kind == "slot":              # a parameter slot: the loop's P<k>
            return f"P{e.value.index[0]}"
        if e.value not in names:
            raise TracingError(f"the equations use {e.value}, which is not available there "
                               f"(an output reads an input it does not declare as fed through)")
        return names[e.value]
    return names[e.key]


def _call(op: str, args: list[str]) -> str:
    if op in INFIX:
        return f"{args[0]} {INFIX[op]} {args[1]}"
    if op == "neg":
        return f"-{args[0]}"
    return f"_{op}({', '.join(args)})"


def emit(writer: Writer, roots: list[Expr], names: dict) -> list[str]:
    """Write assignments computing ``roots``; return the operand text of each root.

    ``names`` maps Symbols (and already computed node keys) to variable names; computed
    nodes are added to it, so a later call reuses them.
    """
    for node in nodes_in_order(roots):
        if node.key in names:
            continue
        name = writer.temp()
        writer.line(f"{name} = {_call(node.op, [operand(a, names) for a in node.args])}")
        names[node.key] = name
    return [operand(r, names) for r in roots]


def inline(expr: Expr, names: dict) -> str:
    """``expr`` as one parenthesised Python expression over the names of its symbols."""
    if expr.op in ("const", "sym"):
        return operand(expr, names)
    text = _call(expr.op, [inline(a, names) for a in expr.args])
    return f"({text})" if expr.op in INFIX or expr.op == "neg" else text


def depends_on(roots: list[Expr], kinds: set[str]) -> set:
    """Keys of the nodes under ``roots`` that depend on a symbol of one of ``kinds``."""
    dependent: set = set()
    for node in nodes_in_order(roots):
        if any((a.op == "sym" and a.value.kind in kinds) or a.key in dependent
               for a in node.args):
            dependent.add(node.key)
    return dependent
