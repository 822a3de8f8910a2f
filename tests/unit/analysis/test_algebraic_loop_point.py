"""Operating point and linear model of a diagram with a nonlinear algebraic loop, against
the loop solved by hand.

q = r - x + 0.5 sin(q) (a sum of r, the plant's output and 0.5 sin q: an algebraic loop
through q's sum, sin and the gain), the plant x' = -x + q (1/(s + 1)). At the steady state
x = q, so 2 q - 0.5 sin q = r. Linearised there, c = cos q*: dq = (dr - dx) / (1 - 0.5 c),
so dx' = -(1 + 1/(1 - 0.5 c)) dx + dr / (1 - 0.5 c): one pole at -(1 + 1/(1 - 0.5 c)) and a
DC gain r -> x of 1 / (2 - 0.5 c).
"""
from __future__ import annotations

import json

import control
import numpy as np
import pytest
from scipy.optimize import brentq

import cosim
from cosim.analysis.model import linear_model
from cosim.analysis.trim import trim
from cosim.cli.main import main
from cosim.core.errors import LinearizationError

R = 1.0
LOOP = """
simulation: {t_end: 20.0, step: 0.01, algebraic_loops: solve}
blocks:
  ref: {type: constant, value: [1.0]}
  q: {type: sum, signs: "+-+", size: 1}
  sine: {type: function, function: sin, size: 1}
  half: {type: gain, k: [0.5]}
  plant: {type: transfer_function, numerator: [1.0], denominator: [1.0, 1.0]}
connections:
  - [ref.y, q.u1]
  - [plant.y, q.u2]
  - [half.y, q.u3]
  - [q.y, sine.u]
  - [sine.y, half.u]
  - [q.y, plant.u]
"""


@pytest.fixture
def diagram(tmp_path):
    path = tmp_path / "loop.yaml"
    path.write_text(LOOP)
    return cosim.load(str(path))


def by_hand():
    """q* of 2 q - 0.5 sin q = r (brentq), the pole and DC gain of the linearised loop."""
    q = brentq(lambda q: 2 * q - 0.5 * np.sin(q) - R, -10.0, 10.0, xtol=1e-15)
    c = np.cos(q)
    return q, -(1 + 1 / (1 - 0.5 * c)), 1 / (2 - 0.5 * c)


def test_trim_solves_the_loop_at_the_steady_state(diagram):
    q, _, _ = by_hand()
    point = trim(diagram)
    # plant 1/(s + 1) in canonical form: y = x, the state is the plant's output
    assert point.states["plant"] == [pytest.approx(q, abs=1e-12)]
    assert q == pytest.approx(0.6516, abs=1e-4)          # not the loop-free answer 0.5


def test_linear_model_at_the_trimmed_point_is_the_hand_solved_loop(diagram):
    q, pole, gain = by_hand()
    model = linear_model(diagram, ["ref.y"], ["plant.y"], point=trim(diagram))
    assert control.poles(model.system) == pytest.approx([pole], rel=1e-10)
    assert float(np.real(control.dcgain(model.system))) == pytest.approx(gain, rel=1e-10)
    # the loop signal's own value at the point, from the model's operating values
    q_model = linear_model(diagram, ["ref.y"], ["q.y"], point=trim(diagram))
    assert float(np.real(control.dcgain(q_model.system))) == pytest.approx(
        gain, rel=1e-10)          # at the steady state dq = dx


def test_the_master_settles_where_trim_says(diagram):
    q, _, _ = by_hand()
    results = cosim.run(diagram)
    assert results["q.y"][-1][0] == pytest.approx(q, abs=1e-7)       # exp(-2.6 * 20)


def test_at_t0_the_loop_is_solved_from_the_initial_state(diagram):
    # x = 0: q = 1 + 0.5 sin q, dq/dx = -1 / (1 - 0.5 cos q)
    q0 = brentq(lambda q: q - 0.5 * np.sin(q) - R, -10.0, 10.0, xtol=1e-15)
    model = linear_model(diagram, ["ref.y"], ["q.y"])
    # q's response to r: 1/(1 - 0.5 c0) directly, and through the plant
    D = float(np.asarray(model.system.D)[0, 0])
    assert D == pytest.approx(1 / (1 - 0.5 * np.cos(q0)), rel=1e-10)


def test_cli_analyze_trim_of_a_diagram_with_a_loop(diagram, tmp_path, capsys):
    q, pole, gain = by_hand()
    code = main(["analyze", diagram.file, "--input", "ref.y", "--output", "plant.y", "--trim",
                 "--out", str(tmp_path / "report")])
    assert code == 0, capsys.readouterr().err
    model = json.loads((tmp_path / "report" / "report.json").read_text())["model"]
    assert model["operating_point"]["how"] == "trimmed (dx/dt = 0)"
    assert model["operating_point"]["states"]["plant"] == [pytest.approx(q, abs=1e-12)]
    assert model["poles"] == [[pytest.approx(pole, rel=1e-10), 0.0]]
    assert model["channels"][0]["dc_gain"] == pytest.approx(gain, rel=1e-10)


def test_a_loop_with_no_solution_is_a_linearization_error(tmp_path):
    path = tmp_path / "none.yaml"
    # q = r + q has no solution: its Jacobian 1 - 1 is singular
    path.write_text(LOOP.replace('signs: "+-+"', 'signs: "+-+"').replace(
        "k: [0.5]", "k: [1.0]").replace("function: sin", "function: square"))
    with pytest.raises(LinearizationError, match="at the operating point"):
        linear_model(cosim.load(str(path)), ["ref.y"], ["plant.y"])
