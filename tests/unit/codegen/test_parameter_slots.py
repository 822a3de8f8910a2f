"""cosim/codegen/parameter_slots.py: the one classification (const / param / other) and
rewriting of parameter-only sub-expressions that the generated and compiled loops share."""
from __future__ import annotations

import pytest

from cosim.codegen.parameter_slots import parameter_rewriter
from cosim.codegen.symbolic import Symbol, constant, symbol
from cosim.core.errors import TracingError


def _slots(lone: bool):
    values = {Symbol("param", ("k",)): constant(4.0), Symbol("param", ("d",)): constant(0.5)}
    made: list[tuple] = []

    def new_slot(e, value):
        made.append((e.key, value))
        return symbol("slot", len(made) - 1)

    return parameter_rewriter(values, new_slot, lone_parameters=lone), made


def test_largest_parameter_only_sub_expressions_become_one_slot_each():
    rewrite, made = _slots(lone=True)
    k, d, x = symbol("param", "k"), symbol("param", "d"), symbol("state", 0)
    first = rewrite(x * (1.0 / k) + d / k)
    second = rewrite((1.0 / k) - x)                       # the same 1/k: the same slot
    assert [value for _, value in made] == [0.25, 0.125]
    assert first.key == (x * symbol("slot", 0) + symbol("slot", 1)).key
    assert second.key == (symbol("slot", 0) - x).key
    assert rewrite(constant(3.0)).key == ("const", 3.0)   # constants stay


def test_a_lone_parameter_is_a_slot_only_when_asked():
    rewrite, made = _slots(lone=True)
    assert rewrite(symbol("param", "k") * symbol("state", 0)).args[0].key == \
        ("sym", Symbol("slot", (0,)))
    rewrite, made = _slots(lone=False)
    product = rewrite(symbol("param", "k") * symbol("state", 0))
    assert product.args[0].key == ("sym", Symbol("param", ("k",))) and made == []


def test_a_parameter_expression_that_does_not_fold_is_refused():
    zero = Symbol("param", ("z",))
    rewrite_zero = parameter_rewriter({zero: constant(0.0)}, lambda e, v: e,
                                      lone_parameters=False)
    with pytest.raises(TracingError, match="does not fold"):
        rewrite_zero(symbol("state", 0) + 1.0 / symbol("param", "z"))
