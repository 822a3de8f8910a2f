"""Parameter-only sub-expressions as run-time slots, for the generated and the compiled
loops alike.

A traced expression is classified bottom-up as ``const`` (constants only), ``param``
(parameters, possibly with constants) or ``other`` (anything involving time, state or
inputs). Each largest ``param`` sub-expression (``1/phi``, ``d0/phi``) is replaced by a
slot the loop is given at run time, its value computed once by the same constant folding
(``substitute``: the same IEEE operations) that made it a constant when parameters were
folded in, so the numbers are unchanged.
"""
from __future__ import annotations

from typing import Callable, Mapping

from cosim.codegen.symbolic import Expr, Symbol, substitute
from cosim.core.errors import TracingError


def parameter_rewriter(values: Mapping[Symbol, Expr], new_slot: Callable[[Expr, float], Expr],
                       lone_parameters: bool) -> Callable[[Expr], Expr]:
    """A function rewriting an expression with each largest sub-expression of the
    parameters ``values`` (symbol -> constant) alone replaced by ``new_slot(e, value)``,
    called once per distinct such sub-expression ``e`` (by structure), ``value`` its
    folded float. A lone parameter symbol becomes a slot too if ``lone_parameters``, else
    it stays as it is. Memoised across calls (the traces share nodes; by ``id``, each node
    kept alive with its entry so that no id is reused). TracingError for a parameter
    expression that does not fold to a number (``x / 0``)."""
    kinds: dict[int, tuple[Expr, str]] = {}
    done: dict[int, tuple[Expr, Expr]] = {}
    made: dict[tuple, Expr] = {}
    fold_memo: dict = {}

    def kind(e: Expr) -> str:
        entry = kinds.get(id(e))
        if entry is None:
            if e.op == "const":
                found = "const"
            elif e.op == "sym":
                found = "param" if e.value in values else "other"
            else:
                parts = {kind(a) for a in e.args}
                found = "other" if "other" in parts else "param" if "param" in parts \
                    else "const"
            kinds[id(e)] = e, found
            return found
        return entry[1]

    def rewrite(e: Expr) -> Expr:
        entry = done.get(id(e))
        if entry is not None:
            return entry[1]
        if e.op == "const" or (e.op == "sym" and not (lone_parameters and e.value in values)):
            result = e
        elif kind(e) == "param":
            result = made.get(e.key)
            if result is None:
                folded = substitute(e, values, fold_memo)
                if folded.op != "const":
                    raise TracingError("a parameter expression that does not fold")
                result = made[e.key] = new_slot(e, float(folded.value))
        else:
            result = Expr(e.op, tuple(rewrite(a) for a in e.args), e.value)
        done[id(e)] = e, result
        return result

    return rewrite
