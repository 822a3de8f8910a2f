"""The library's sources and static blocks against numpy's own formulas (independent
references: numpy.interp, numpy's ufuncs, a hand-written chirp phase), on floats and traced."""
from __future__ import annotations

import math

import numpy as np
import pytest

import blocks
import cosim
from cosim.codegen.symbolic import trace_block
from cosim.core.errors import ParameterError
from cosim.core.mathops import FLOAT_MATH as M

T = np.linspace(0.0, 3.0, 31)


def values(block, t, u=()):
    return block.outputs(M, float(t), [], [list(v) for v in u])


def test_ramp_sine_clock_are_their_formulas():
    ramp = blocks.Ramp("r", slope=[2.0, -1.0], start_time=1.0, initial=[0.5])
    sine = blocks.Sine("s", amplitude=2.0, frequency=3.0, phase=0.25, bias=[1.0, -1.0])
    for t in T:
        assert values(ramp, t)[0] == pytest.approx(
            [0.5 + 2.0 * max(t - 1.0, 0.0), 0.5 - max(t - 1.0, 0.0)], abs=1e-15)
        assert values(sine, t)[0] == pytest.approx(
            [2.0 * np.sin(3.0 * t + 0.25) + 1.0, 2.0 * np.sin(3.0 * t + 0.25) - 1.0], abs=1e-14)
        assert values(blocks.Clock("c"), t) == [[t]]
    assert ramp.output_ports[0].size == 2 and sine.output_ports[0].size == 2


def test_chirp_frequency_is_the_derivative_of_its_phase():
    chirp = blocks.Chirp("c", amplitude=1.5, f0=0.5, f1=4.0, t1=2.0)
    t, dt = np.linspace(0.0, 3.0, 3001), 1e-6
    # instantaneous frequency f(t) = f0 + (f1 - f0) t / t1: y = A sin(2 pi int_0^t f)
    phase = 2 * np.pi * (0.5 * t + 3.5 * t ** 2 / 4.0)
    y = [values(chirp, s)[0][0] for s in t]
    assert np.max(np.abs(np.array(y) - 1.5 * np.sin(phase))) < 1e-12
    # the frequency at t1 is f1 (numerically from the phase of the block's own argument)
    angle = lambda s: math.asin(values(chirp, s)[0][0] / 1.5)
    assert (angle(0.1 + dt) - angle(0.1 - dt)) / (2 * dt) / (2 * np.pi) == pytest.approx(
        0.5 + 3.5 * 0.1 / 2.0, rel=1e-6)


def test_product_multiplies_and_divides():
    product = blocks.Product("p", ops="*/*", size=2)
    assert values(product, 0, [[2.0, 3.0], [4.0, -2.0], [5.0, 1.0]]) == [[2.5, -1.5]]
    assert values(blocks.Product("q", ops="/"), 0, [[4.0]]) == [[0.25]]
    with pytest.raises(ParameterError, match=r"\* and /"):
        blocks.Product("bad", ops="*+")


@pytest.mark.parametrize("name", blocks.functions.FUNCTIONS)
def test_function_is_numpys(name):
    reference = {"sign": np.sign, "square": np.square, "reciprocal": np.reciprocal,
                 "asin": np.arcsin, "acos": np.arccos, "atan": np.arctan,
                 "round": lambda v: np.sign(v) * np.floor(np.abs(v) + 0.5)}.get(
        name, getattr(np, name, None))
    samples = [-2.5, -0.5, -0.3, 0.0, 0.4, 0.5, 0.9, 1.5, 2.5]
    if name in ("sqrt", "log", "log10"):
        samples = [0.1, 0.5, 2.0, 9.0]
    if name in ("asin", "acos"):
        samples = [-0.9, -0.5, 0.0, 0.3, 1.0]
    if name == "reciprocal":
        samples = [-2.0, 0.5, 4.0]
    block = blocks.Function("f", function=name, size=len(samples))
    assert values(block, 0, [samples])[0] == pytest.approx(reference(np.array(samples)),
                                                           rel=1e-15, abs=1e-15)


def test_min_max_over_elements_and_over_inputs():
    assert values(blocks.MinMax("m", size=3), 0, [[3.0, -1.0, 2.0]]) == [[-1.0]]
    both = blocks.MinMax("m", mode="max", inputs=3, size=2)
    assert values(both, 0, [[1.0, 5.0], [2.0, -1.0], [0.0, 4.0]]) == [[2.0, 5.0]]
    assert both.output_ports[0].size == 2


def test_selector_and_matrix_gain():
    selector = blocks.Selector("s", indices=[2, 0, 2])
    assert selector.input_ports[0].size == 3
    assert values(selector, 0, [[1.0, 2.0, 3.0]]) == [[3.0, 1.0, 3.0]]
    with pytest.raises(ParameterError, match="< size"):
        blocks.Selector("s", indices=[3], size=2)
    K = np.array([[1.0, 2.0, 0.5], [0.0, -1.0, 3.0]])
    gain = blocks.Gain("K", K=K.tolist())
    u = np.array([0.3, -1.2, 2.0])
    assert values(gain, 0, [u])[0] == pytest.approx(K @ u, abs=1e-15)
    assert [p.size for p in gain.input_ports + gain.output_ports] == [3, 2]
    with pytest.raises(ParameterError, match="one of them"):
        blocks.Gain("g", k=[1.0], K=[[1.0]])


def test_expression_evaluates_onto_the_math_namespace():
    block = blocks.Expression("e", expression="k*u1*sin(u2) - t", inputs=["u1", "u2"],
                              parameters={"k": 2.0}, size=2)
    out = values(block, 0.5, [[1.0, 3.0], [0.2, -0.4]])[0]
    assert out == pytest.approx([2 * 1.0 * np.sin(0.2) - 0.5, 2 * 3.0 * np.sin(-0.4) - 0.5],
                                abs=1e-15)
    power = blocks.Expression("p", expression="-u**2 + atan2(u, 2) * pi + e")
    assert values(power, 0, [[1.5]])[0][0] == pytest.approx(
        -2.25 + math.atan2(1.5, 2) * math.pi + math.e, abs=1e-15)
    traced = trace_block(block)
    assert "sin" in str(traced.outputs) and "time" in str(traced.outputs)


@pytest.mark.parametrize("text, message", [
    ("k*u1*foo(u2)", "unknown function 'foo' at position 6"),
    ("k*q", "unknown name .q. at position 3"),
    ("  u1 + zz", "unknown name .zz. at position 8"),
    ("u1 if u2 else 1", "'IfExp' is not allowed at position 1"),
    ("__import__('os').system('x')", "not allowed|unknown function"),
    ("u1.real", "'Attribute' is not allowed"),
    ("u1 > 2", "'Compare' is not allowed"),
    ("sin(u1, u2)", r"sin\(\) takes 1 argument"),
    ("'text'", "is not a number"),
    ("u1 +", "syntax error"),
])
def test_expression_refuses_what_is_not_a_formula(text, message):
    with pytest.raises(ParameterError, match=message):
        blocks.Expression("e", expression=text, inputs=["u1", "u2"], parameters={"k": 2.0})


def test_expression_input_names_must_differ_from_t_y_and_parameters():
    for inputs, parameters in ((["y"], {}), (["t"], {}), (["k"], {"k": 1.0})):
        with pytest.raises(ParameterError, match="used twice"):
            blocks.Expression("e", expression="1", inputs=inputs, parameters=parameters)


@pytest.mark.parametrize("text, message", [("k*u9", "unknown name 'u9'")])
def test_expression_names_an_unknown_input(text, message):
    with pytest.raises(ParameterError, match=message):
        blocks.Expression("e", expression=text, inputs=["u1", "u2"], parameters={"k": 2.0})


def test_lookup_tables_are_numpys_interpolation():
    breakpoints, table = [-1.0, 0.0, 0.5, 2.0], [1.0, 0.0, 2.0, -1.0]
    clip = blocks.LookupTable("l", breakpoints=breakpoints, values=table, size=1)
    linear = blocks.LookupTable("l", breakpoints=breakpoints, values=table,
                                extrapolation="linear")
    for v in np.linspace(-3.0, 4.0, 141):
        assert values(clip, 0, [[v]])[0][0] == pytest.approx(
            np.interp(v, breakpoints, table), abs=1e-14)
        slope = (-1.0 - 2.0) / 1.5 if v > 2.0 else (-1.0 if v < -1.0 else None)
        expected = np.interp(v, breakpoints, table) if slope is None else (
            -1.0 + slope * (v - 2.0) if v > 2.0 else 1.0 + slope * (v + 1.0))
        assert values(linear, 0, [[v]])[0][0] == pytest.approx(expected, abs=1e-14)
    with pytest.raises(ParameterError, match="strictly increasing"):
        blocks.LookupTable("l", breakpoints=[0.0, 0.0], values=[1.0, 2.0])


def test_lookup_table_2d_is_scipys_bilinear_interpolation():
    from scipy.interpolate import RegularGridInterpolator
    rows, columns = [0.0, 1.0, 3.0], [-1.0, 0.0, 2.0, 2.5]
    table = np.array([[0.0, 1.0, 2.0, 0.5], [1.0, 2.0, 4.0, 3.0], [-2.0, 0.0, 1.0, 1.0]])
    reference = RegularGridInterpolator((rows, columns), table)
    block = blocks.LookupTable2D("t", row_breakpoints=rows, column_breakpoints=columns,
                                 table=table.tolist(), size=2)
    rng = np.random.default_rng(2)
    for _ in range(50):
        a, b = rng.uniform(-0.5, 3.5, 2), rng.uniform(-1.5, 3.0, 2)
        expected = reference(np.column_stack([np.clip(a, 0, 3), np.clip(b, -1, 2.5)]))
        assert values(block, 0, [a, b])[0] == pytest.approx(expected, abs=1e-13)


def test_static_blocks_run_in_a_diagram_on_every_engine():
    text = """
simulation: {t_end: 1.0, step: 0.01}
blocks:
  c: {type: clock}
  s: {type: sine, amplitude: 2.0, frequency: 3.0}
  e: {type: expression, expression: "u1*u2 + tanh(u1)", inputs: [u1, u2]}
  f: {type: function, function: square}
  l: {type: lookup_table, breakpoints: [0.0, 1.0], values: [0.0, 10.0]}
connections:
  - [c.y, e.u1]
  - [s.y, e.u2]
  - [e.y, f.u]
  - [c.y, l.u]
"""
    runs = {engine: cosim.run(cosim.diagram_from_text(
        text, overrides={"simulation.engine": engine})) for engine in ("interpreted",
                                                                       "generated")}
    t = runs["generated"].time
    expected = (t * 2 * np.sin(3 * t) + np.tanh(t)) ** 2
    for run in runs.values():
        assert np.max(np.abs(run["f.y[0]"] - expected)) < 1e-12
        assert np.max(np.abs(run["l.y[0]"] - 10 * t)) < 1e-12
    assert runs["generated"].summary["engine"] == "generated"
