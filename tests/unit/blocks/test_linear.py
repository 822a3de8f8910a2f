"""Linear blocks built with python-control, and their exact discretisation."""
from __future__ import annotations

import math

import numpy as np
import pytest

import blocks
import cosim
from cosim.core.errors import ParameterError
from cosim.core.methods import zero_order_hold


def test_low_pass_is_gain_cutoff_over_s_plus_cutoff():
    lag = blocks.TransferFunction("actuator", cutoff=100.0, gain=1.0, size=2)
    A, B, C, D = (np.array(M) for M in lag.linear_model())
    assert np.allclose(np.linalg.eigvals(A), [-100, -100])
    dc = C @ np.linalg.solve(-A, B) + D
    assert np.allclose(dc, np.eye(2))
    assert lag.feedthrough["y"] == ()


def test_numerator_denominator_form_and_feedthrough():
    lead = blocks.TransferFunction("lead", numerator=[1.0, 2.0], denominator=[1.0, 10.0])
    assert lead.feedthrough["y"] == ("u",)
    with pytest.raises(ParameterError, match="proper"):
        blocks.TransferFunction("bad", numerator=[1.0, 2.0, 3.0], denominator=[1.0, 1.0])
    with pytest.raises(ParameterError, match="numerator"):
        blocks.TransferFunction("bad")


def test_zero_order_hold_of_a_lag_is_exact():
    Ad, Bd = zero_order_hold([[-100.0]], [[1.0]], 0.001)
    assert Ad[0, 0] == pytest.approx(math.exp(-0.1), abs=1e-15)
    assert Bd[0, 0] == pytest.approx((1 - math.exp(-0.1)) / 100, abs=1e-15)


def test_step_response_of_the_actuator_matches_1_minus_exp(write_yaml):
    path = write_yaml("""
        simulation: {t_end: 0.1, step: 0.001}
        blocks:
          one: {type: constant, value: [1.0]}
          actuator: {type: transfer_function, cutoff: 100.0}
        connections:
          - [one.y, actuator.u]
        """)
    # Jacobi: the input is held, so the exact zero-order hold leaves only rounding
    held = cosim.run(cosim.load(path, {"simulation.coupling": "jacobi"}))
    expected = 1.0 - np.exp(-100.0 * held.time)
    assert np.max(np.abs(held["actuator.y[0]"] - expected)) < 1e-12
    # continuous (the default): RK4 on y' = a (1 - y) multiplies 1 - y by its stability
    # polynomial R = 1 - z + z^2/2 - z^3/6 + z^4/24 (z = h a = 0.1) per step, so
    # y_k = 1 - R^k exactly: the error is RK4's own (3.3e-7 at most), to rounding
    solved = cosim.run(cosim.load(path))
    z = 0.001 * 100.0
    R = 1.0 - z + z**2 / 2 - z**3 / 6 + z**4 / 24
    rk4 = 1.0 - R ** np.arange(len(solved.time))
    assert np.max(np.abs(solved["actuator.y[0]"] - rk4)) < 1e-14
    assert np.max(np.abs(solved["actuator.y[0]"] - expected)) == pytest.approx(3.33e-7, rel=0.01)


def test_state_space_checks_shapes():
    with pytest.raises(ParameterError, match="'B' must have 2 rows"):
        blocks.StateSpace("ss", A=[[0, 1], [-1, 0]], B=[[1]], C=[[1, 0]])
    ss = blocks.StateSpace("ss", A=[[0, 1], [-1, 0]], B=[[0], [1]], C=[[1, 0]], x0=[1, 0])
    assert ss.initial_state == [1.0, 0.0]


@pytest.mark.parametrize("parameters", [
    {"cutoff": 100.0, "gain": 1.0, "size": 2},
    {"numerator": [1.0, 2.0, 3.0], "denominator": [1.0, 4.0, 5.0, 6.0], "size": 3},
    {"numerator": [2.0, 1.0], "denominator": [3.0, 4.0, 5.0]},
    {"numerator": [5.0], "denominator": [2.0, 3.0]},
])
def test_realisation_is_python_controls_to_the_bit(parameters):
    """The block realises its channel without python-control (so that building a diagram
    does not import it), in the same controllable canonical form: same A, B, C, D bits."""
    import control
    block = blocks.TransferFunction("tf", **parameters)
    siso = control.ss(control.tf(*block.channel))
    expected = siso if block.p.size == 1 else control.append(*[siso] * block.p.size)
    for mine, theirs in zip(block.matrices, (expected.A, expected.B, expected.C, expected.D)):
        assert np.array_equal(mine, np.asarray(theirs, dtype=float))


@pytest.mark.parametrize("n, m", [(1, 1), (2, 2), (3, 2), (5, 1)])
def test_zero_order_hold_is_python_controls_c2d_to_the_bit(n, m):
    """The exact discretisation, now without python-control, gives c2d's bits."""
    import control
    rng = np.random.default_rng(n * 10 + m)
    A, B = rng.normal(size=(n, n)) * 50.0, rng.normal(size=(n, m))
    discrete = control.c2d(control.ss(A, B, np.zeros((1, n)), np.zeros((1, m))), 1e-3,
                           method="zoh")
    Ad, Bd = zero_order_hold(A, B, 1e-3)
    assert np.array_equal(Ad, discrete.A) and np.array_equal(Bd, discrete.B)
