"""An integration method of ``cosim.core.methods`` traced into expressions, for the emitters.

``trace_method`` calls the method's coefficient, stage and update formulas with symbols
instead of numbers: ``dt`` (the step), ``x`` (one state element), ``k`` (j,) (that
element of stage j's derivative) and ``c`` (name,) (a coefficient). The generated Python
loop and the C runtime write these expressions out, so every engine performs exactly the
operations of the one definition.
"""
from __future__ import annotations

from dataclasses import dataclass

from cosim.codegen.symbolic import Expr, Symbol, as_expr, symbol
from cosim.core.methods import ExplicitMethod

STEP = Symbol("dt")
STATE = Symbol("x")


def stage_derivative(j: int) -> Symbol:
    """The symbol of stage j's derivative element."""
    return Symbol("k", (j,))


def coefficient(name: str) -> Symbol:
    """The symbol of the step coefficient ``name``."""
    return Symbol("c", (name,))


@dataclass(frozen=True)
class TracedMethod:
    """A method's formulas as expressions; see the module docstring for the symbols."""

    method: ExplicitMethod
    coefficients: dict[str, Expr]          # over STEP
    stage_times: tuple[str | None, ...]    # coefficient added to the start time, per stage
    stage_states: tuple[Expr, ...]         # over STATE, earlier stage derivatives, coefficients
    update: Expr                           # over STATE, every stage derivative, coefficients

    def stage_is_start(self, j: int) -> bool:
        """Stage j evaluates at the step's start state itself (no new state to compute)."""
        e = self.stage_states[j]
        return e.op == "sym" and e.value == STATE


def trace_method(method: ExplicitMethod) -> TracedMethod:
    """The method's coefficient, stage and update formulas as expressions."""
    coefficients = {name: as_expr(value)
                    for name, value in method.coefficients(symbol("dt")).items()}
    c = {name: symbol("c", name) for name in coefficients}
    x = symbol("x")
    k = [symbol("k", j) for j in range(len(method.stages))]
    states = tuple(as_expr(stage.state(x, k[:j], c)) for j, stage in enumerate(method.stages))
    return TracedMethod(method, coefficients, tuple(s.time for s in method.stages), states,
                        as_expr(method.update(x, k, c)))
