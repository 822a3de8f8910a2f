"""The library's continuous linear blocks against python-control: the same transfer
function (from the blocks' own parameters, not their matrices), the step response through
the master, and linear_model() against the equations."""
from __future__ import annotations

import control
import numpy as np
import pytest

import blocks
import cosim
from cosim.core.errors import ParameterError
from cosim.core.mathops import FLOAT_MATH as M

s = control.TransferFunction.s
CASES = {
    "first_order": (blocks.FirstOrder("b", k=2.0, tau=0.5), 2.0 / (0.5 * s + 1)),
    "second_order": (blocks.SecondOrder("b", k=1.5, wn=5.0, zeta=0.2),
                     1.5 * 25.0 / (s ** 2 + 2 * 0.2 * 5.0 * s + 25.0)),
    "derivative": (blocks.Derivative("b", tau=0.05), s / (0.05 * s + 1)),
    "zero_pole_gain": (blocks.ZeroPoleGain("b", zeros=[-1.0], poles=["-2+3j", "-2-3j", -4],
                                           gain=13.0),
                       13.0 * (s + 1) / ((s ** 2 + 4 * s + 13) * (s + 4))),     # -2 +- 3j
    "pid": (blocks.Pid("b", kp=2.0, ki=1.5, kd=0.1, n=50.0),
            2.0 + 1.5 / s + 0.1 * 50.0 * s / (s + 50.0)),
}


@pytest.mark.parametrize("name", CASES)
def test_linear_model_is_the_transfer_function(name):
    block, expected = CASES[name]
    A, B, C, D = block.linear_model()
    mine = control.ss2tf(control.StateSpace(A, B, C, D))
    reference = expected
    for w in (0.1, 1.0, 7.0, 100.0):
        assert complex(mine(1j * w)) == pytest.approx(complex(reference(1j * w)), rel=1e-12)


@pytest.mark.parametrize("name", CASES)
def test_equations_agree_with_linear_model(name):
    block, _ = CASES[name]
    A, B, C, D = (np.array(m, dtype=float) for m in block.linear_model())
    rng = np.random.default_rng(4)
    for _ in range(5):
        x, u = rng.normal(size=block.state_size), rng.normal(size=1)
        dx = block.derivatives(M, 0.0, list(x), [list(u)])
        y = block.outputs(M, 0.0, list(x), [list(u)])[0]
        assert np.allclose(dx, A @ x + B @ u, rtol=1e-13, atol=1e-13)
        assert np.allclose(y, C @ x + D @ u, rtol=1e-13, atol=1e-13)


def given(block) -> dict:
    """A block's parameter values, without those left out (None)."""
    return {k: v for k, v in block.parameter_values().items() if v is not None}


def _step_run(block, t_end=2.0, step=1e-3):
    diagram = cosim.Diagram()
    diagram.add(blocks.Constant("one", value=[1.0]), block)
    diagram.connect("one.y", f"{block.name}.u")
    diagram.settings.t_end, diagram.settings.step = t_end, step
    return cosim.run(diagram)


@pytest.mark.parametrize("name", [n for n in CASES if n != "derivative"])
def test_step_response_through_the_master_is_python_controls(name):
    block, expected = CASES[name]
    run = _step_run(type(block)("b", **given(block)))
    _, y = control.step_response(expected, T=run.time)
    if name == "pid":        # kp + kd n at t = 0, the integral ramps: python-control's too
        assert run["b.y[0]"][0] == pytest.approx(2.0 + 5.0, abs=1e-12)
    # RK4 on the fastest pole p: error of order (p h)^4 of the response (pid: n = 50 rad/s,
    # (0.05)^4 = 6e-6 of kd n = 5; measured 1e-7)
    bound = 1e-6 if name == "pid" else 1e-9
    assert np.max(np.abs(run["b.y[0]"] - y)) < bound * max(1.0, np.max(np.abs(y)))


def test_derivative_of_a_sine_is_the_analytic_response():
    diagram = cosim.diagram_from_text("""
simulation: {t_end: 5.0, step: 0.001}
blocks:
  s: {type: sine, frequency: 2.0}
  d: {type: derivative, tau: 0.02}
connections: [[s.y, d.u]]
""")
    run = cosim.run(diagram)
    t, w, tau = run.time, 2.0, 0.02
    # analytic: tau x' = sin(w t) - x, x(0) = 0, and y = (u - x) / tau
    x = (np.sin(w * t) - w * tau * np.cos(w * t) + w * tau * np.exp(-t / tau)) / (
        1 + (w * tau) ** 2)
    # RK4 on the pole 1/tau = 50 rad/s at h = 1 ms: of order (h / tau)^4 = 6e-6 of the
    # transient's amplitude; measured 4e-8
    assert np.max(np.abs(run["d.y[0]"] - (np.sin(w * t) - x) / tau)) < 1e-6
    _, y = control.forced_response(s / (tau * s + 1), T=t, U=np.sin(w * t))
    # python-control's own error (u interpolated between samples, h^2 |u''| / 8 times
    # the high-pass gain 1/tau: 2.5e-5)
    assert np.max(np.abs(run["d.y[0]"] - y)) < 5e-5
    late = run.time > 0.2            # after the lag's transient, the derivative within tau w^2
    assert np.max(np.abs(run["d.y[0]"][late] - 2.0 * np.cos(2.0 * run.time[late]))) < 0.1


@pytest.mark.parametrize("name", CASES)
def test_held_input_is_advanced_exactly_by_zero_order_hold(name):
    block, expected = CASES[name]
    diagram = cosim.Diagram()
    diagram.add(blocks.Constant("one", value=[1.0]), type(block)("b", **given(block)))
    diagram.connect("one.y", "b.u")
    diagram.settings.t_end, diagram.settings.coupling = 1.0, "jacobi"
    run = cosim.run(diagram)
    _, y = control.step_response(expected, T=run.time)
    assert np.max(np.abs(run["b.y[0]"] - y)) < 1e-10 * max(1.0, np.max(np.abs(y)))


def test_initial_states_and_channels():
    lag = blocks.FirstOrder("lag", k=2.0, tau=0.5, y0=1.0, size=3)
    assert lag.initial_state == [1.0, 1.0, 1.0] and lag.output_ports[0].size == 3
    pid = blocks.Pid("pid", kp=1.0, ki=2.0, x0=0.25)
    assert pid.outputs(M, 0.0, pid.initial_state, [[0.0]]) == [[0.25]]
    assert blocks.Derivative("d", tau=0.1, u0=1.0).outputs(M, 0.0, [1.0], [[1.0]]) == [[0.0]]


@pytest.mark.parametrize("kwargs, message", [
    ({"zeros": [-1.0, -2.0], "poles": [-1.0]}, "proper"),
    ({"zeros": ["-1+2j"], "poles": [-1.0, -2.0]}, "conjugate pairs"),
    ({"poles": ["x"]}, "not a number"),
])
def test_zero_pole_gain_refuses_bad_roots(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        blocks.ZeroPoleGain("z", **kwargs)


def test_pid_with_setpoint_weighting_is_python_controls_two_input_controller():
    pid = blocks.Pid("c", kp=2.0, ki=1.5, kd=0.1, n=50.0, setpoint_weighting=True, b=0.5,
                     c=0.0)
    assert [p.name for p in pid.input_ports] == ["r", "ym"]
    A, B, C, D = pid.linear_model()
    mine = control.ss2tf(control.StateSpace(A, B, C, D))
    from_r = 2.0 * 0.5 + 1.5 / s                     # b kp + ki/s + 0 (c = 0)
    from_y = -(2.0 + 1.5 / s + 0.1 * 50.0 * s / (s + 50.0))
    for w in (0.3, 3.0, 30.0):
        assert complex(mine[0, 0](1j * w)) == pytest.approx(complex(from_r(1j * w)), rel=1e-12)
        assert complex(mine[0, 1](1j * w)) == pytest.approx(complex(from_y(1j * w)), rel=1e-12)
    x, r, ym = [0.3, -0.2], 1.0, 0.4
    y = pid.outputs(M, 0.0, x, [[r], [ym]])[0][0]
    assert y == pytest.approx(2.0 * (0.5 * r - ym) + 0.3 + 0.1 * 50.0 * (0.0 * r - ym + 0.2))
