"""float_function: substitute's constant folding on floats, the same numbers bit for bit."""
import math
import random

import pytest

from cosim.codegen.symbolic import (
    SYMBOLIC_MATH as m,
    NotFolded,
    Symbol,
    constant,
    float_function,
    substitute,
    symbol,
)


def _folded(expr, values):
    mapping = {Symbol("p", (k,)): constant(v) for k, v in enumerate(values)}
    return substitute(expr, mapping).value


def _expressions():
    a, b, c = symbol("p", 0), symbol("p", 1), symbol("p", 2)
    shared = a * b / 3.0
    return [
        a + b * c - 0.1,
        shared + m.sqrt(shared) - (-a),
        m.sin(a) * m.cos(b) + m.atan2(a, c) / (b + 1.0),
        (a ** 2.0 + m.exp(-b)) / m.abs(c - 0.5),
        1.0 / (a * a) + m.tanh(b) * 1e-17 - c ** 0.5,
    ]


@pytest.mark.parametrize("k", range(5))
def test_values_equal_substitutes_bit_for_bit(k):
    expr = _expressions()[k]
    function = float_function(expr)
    rng = random.Random(k)
    for _ in range(500):
        values = [rng.uniform(0.01, 3.0) for _ in range(3)]
        assert function(values).hex() == float(_folded(expr, values)).hex()


def test_a_division_by_zero_is_not_folded():
    a, b = symbol("p", 0), symbol("p", 1)
    function = float_function(a / (b - 1.0))
    assert function([2.0, 3.0]) == 1.0
    with pytest.raises(NotFolded):
        function([2.0, 1.0])
    assert _folded(a / (b - 1.0), [2.0, 1.0]) is None      # substitute leaves a node too


def test_another_kind_of_symbol_is_refused():
    with pytest.raises(NotFolded):
        float_function(symbol("p", 0) + symbol("x", 1))


def test_non_finite_constants_are_written_as_floats():
    function = float_function(symbol("p", 0) + constant(math.inf))
    assert function([1.0]) == math.inf
