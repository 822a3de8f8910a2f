"""Derivatives of traced expressions against central differences, rule by rule."""
from __future__ import annotations

import math

import pytest

from cosim.codegen.derivative import compile_expressions, derivative
from cosim.codegen.symbolic import SYMBOLIC_MATH as M
from cosim.codegen.symbolic import Symbol, symbol
from cosim.core.mathops import FLOAT_MATH as F

X, Y = Symbol("input", (0, 0)), Symbol("input", (0, 1))

#: f(m, x, y), written against the namespace m, and a point away from every switch
CASES = {
    "polynomial": (lambda m, x, y: 3 * x ** 3 - 2 * x * y + y / x - 1, (0.7, -1.3)),
    "pow of signals": (lambda m, x, y: x ** y, (1.4, 0.6)),
    "trigonometry": (lambda m, x, y: m.sin(x) * m.cos(y) + m.tan(x * y), (0.3, 0.8)),
    "exp log sqrt": (lambda m, x, y: m.exp(x) * m.log(y) + m.sqrt(x + y), (0.4, 1.7)),
    "inverse trig": (lambda m, x, y: m.asin(x) + m.acos(y / 2) + m.atan(x * y)
                     + m.atan2(y, x), (0.35, 0.9)),
    "piecewise": (lambda m, x, y: m.abs(x) + m.min(x, y) + m.max(x, 2 * y) + m.sat(x)
                  + m.sgn(y) * x + m.where(x - y, x * x, y * y) + m.clip(x, -0.5, y),
                  (-0.3, 0.2)),
    "saturated": (lambda m, x, y: m.sat(3 * x) + m.clip(y, -1.0, 0.5) * x, (0.6, 0.9)),
}


@pytest.mark.parametrize("name", list(CASES))
def test_the_derivative_matches_central_differences(name):
    f, (x, y) = CASES[name]
    expr = f(M, symbol("input", 0, 0), symbol("input", 0, 1))
    slopes = compile_expressions([derivative(expr, X), derivative(expr, Y)], [X, Y])(x, y)
    h = 1e-6
    numeric = [(f(F, x + h, y) - f(F, x - h, y)) / (2 * h),
               (f(F, x, y + h) - f(F, x, y - h)) / (2 * h)]
    assert slopes == pytest.approx(numeric, rel=1e-7, abs=1e-8)
    assert any(abs(v) > 0.1 for v in numeric)      # not a test of zeros


def test_a_linear_expression_has_its_coefficient_as_derivative():
    expr = 2.5 * symbol("input", 0, 0) - 4.0 * symbol("input", 0, 1) + 7.0
    assert derivative(expr, X).op == "const" and derivative(expr, X).value == 2.5
    assert derivative(expr, Y).value == -4.0
    assert derivative(expr, Symbol("state", (0,))).value == 0.0


def test_the_compiled_function_returns_every_root_in_order():
    x = symbol("input", 0, 0)
    evaluate = compile_expressions([x * x, M.sin(x), x * x + 1.0], [X])
    assert evaluate(2.0) == (4.0, math.sin(2.0), 5.0)
    assert compile_expressions([], [X])(1.0) == ()
