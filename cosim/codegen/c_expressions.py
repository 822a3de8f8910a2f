"""C statements and expressions from expression graphs: the base of the C emitters.

``emit_assignments`` turns expressions into C statements (one ``const double`` per distinct
node, so common sub-expressions are computed once) assigning them to C lvalues;
``c_expression`` writes one expression inline; ``c_literal`` a double that reads back
exactly; ``c_function`` a C function around a body.
"""
from __future__ import annotations

import math
from typing import Callable, Sequence

from cosim.codegen.symbolic import Expr, Symbol, nodes_in_order
from cosim.core.mathops import MATH_FUNCTIONS

#: the operations written as C infix operators
INFIX = {"add": "+", "sub": "-", "mul": "*", "div": "/"}
_INFIX = INFIX                  # the former private name, for existing callers
#: the C function each operation calls: the math table's, and pow for ``**``
_CALLS = {function.name: function.c_name for function in MATH_FUNCTIONS} | {"pow": "pow"}

SymbolNamer = Callable[[Symbol], str]


def c_literal(value: float) -> str:
    """A C double literal that reads back as exactly ``value``."""
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "INFINITY" if value > 0 else "(-INFINITY)"
    text = repr(float(value))
    return f"({text})" if text.startswith("-") else text


def group_symbol(symbol: Symbol) -> str:
    """C names of the group-level symbols: ``t``, ``p[k]``, ``x[k]``, ``u[k]``, ..."""
    if symbol.kind == "time":
        return "t"
    if len(symbol.index) == 1 and isinstance(symbol.index[0], int):
        return f"{symbol.kind}[{symbol.index[0]}]"
    raise ValueError(f"no C name for symbol {symbol}")


def emit_assignments(roots: Sequence[Expr], targets: Sequence[str],
                     name_of: SymbolNamer = group_symbol, indent: str = "    ") -> list[str]:
    """C statements computing ``roots`` into the lvalues ``targets``."""
    names: dict[tuple, str] = {}

    def ref(e: Expr) -> str:
        if e.op == "const":
            return c_literal(e.value)
        if e.op == "sym":
            return name_of(e.value)
        return names[e.key]

    lines = []
    for node in nodes_in_order(roots):
        code = c_call(node.op, [ref(a) for a in node.args])
        names[node.key] = f"v{len(names)}"
        lines.append(f"{indent}const double {names[node.key]} = {code};")
    lines += [f"{indent}{target} = {ref(root)};" for target, root in zip(targets, roots)]
    return lines


def c_call(op: str, args: list[str]) -> str:
    """Operation ``op`` of the C operands ``args``: infix, negation or a C function call."""
    if op in INFIX:
        return f"{args[0]} {INFIX[op]} {args[1]}"
    if op == "neg":
        return f"-{args[0]}"
    if op in _CALLS:
        return f"{_CALLS[op]}({', '.join(args)})"
    raise ValueError(f"no C code for operation '{op}'")


def c_expression(expr: Expr, name_of: SymbolNamer) -> str:
    """``expr`` as one parenthesised C expression (for element-wise method formulas)."""
    if expr.op == "const":
        return c_literal(expr.value)
    if expr.op == "sym":
        return name_of(expr.value)
    text = c_call(expr.op, [c_expression(a, name_of) for a in expr.args])
    return f"({text})" if expr.op in INFIX or expr.op == "neg" else text


def c_function(signature: str, body: list[str], *arguments: str) -> str:
    """A C function: ``signature`` then ``body`` (statements), each of ``arguments`` cast to
    void first (no unused-parameter warnings)."""
    unused = [f"    (void){a};" for a in arguments]
    return signature + " {\n" + "\n".join(unused + body) + "\n}\n"


#: the former private names, for existing callers
_c_call, _function = c_call, c_function
