"""A hybrid block inside an algebraic loop (issue 22): the loop is solved by the loop
solver at every evaluation, events and instants included, and the block's crossings read
the solved signals. A saturation whose mode is its discrete state, in the loop
v = r(t) - k sat(v), against the analytic solution and switching times."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

import cosim
from cosim.core.block import Block, Param, Reset
from cosim.core.errors import DiagramError
from cosim.solvers.run import check_before_run
from tests.hybrid_blocks import DiscretePI, Integrator, diagram

A, K = 3.0, 0.5


class Sine(Block):
    type_name = "test_loop_sine"

    def configure(self):
        self.add_output("y", 1, depends_on=[])

    def outputs(self, m, t, x, u):
        return [[A * m.sin(t)]]


class Saturation(Block):
    """y = u inside [-1, 1], else the limit; the mode d (-1, 0, 1) is changed by its two
    crossings (Simulink's saturation with zero-crossing detection)."""

    type_name = "test_loop_saturation"

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=["u"])
        self.initial_discrete_state = [0.0]
        self.add_zero_crossing("upper", "either")
        self.add_zero_crossing("lower", "either")

    def outputs(self, m, t, x, u, d):
        return [[m.where(d[0] == 0.0, u[0][0], d[0])]]

    def zero_crossings(self, m, t, x, u, d):
        return [u[0][0] - 1.0, u[0][0] + 1.0]

    def on_event(self, m, t, x, u, d, event):
        v = u[0][0]
        return Reset(d=[1.0 if v >= 1.0 else (-1.0 if v <= -1.0 else 0.0)])


class Feedback(Block):
    """v = r - k y."""

    type_name = "test_loop_feedback"

    def configure(self):
        self.add_input("r", 1)
        self.add_input("y", 1)
        self.add_output("v", 1, depends_on=["r", "y"])

    def outputs(self, m, t, x, u):
        return [[u[0][0] - K * u[1][0]]]


def exact_v(t):
    """The loop's solution: v = r / (1 + k) while |v| < 1, else v = r - k sgn(r)."""
    r = A * np.sin(t)
    return np.where(np.abs(r) < 1.0 + K, r / (1.0 + K), r - K * np.sign(r))


def test_a_saturation_in_an_algebraic_loop_switches_at_the_analytic_times():
    d = diagram(Sine("r"), Feedback("fb"), Saturation("sat"), Integrator("i"),
                connections=[("r.y", "fb.r"), ("sat.y", "fb.y"), ("fb.v", "sat.u"),
                             ("fb.v", "i.u")], t_end=6.0, algebraic_loops="solve")
    results = cosim.run(d)
    assert results.summary["status"] == "ok", results.summary.get("message")
    assert results.summary["engine"] == "interpreted"
    # v reaches +-1 where |r| = 1 + k: sin t = 0.5, so t = pi/6, 5pi/6, 7pi/6, 11pi/6
    expected = [math.pi / 6, 5 * math.pi / 6, 7 * math.pi / 6, 11 * math.pi / 6]
    times = [e[0] for e in results.events]
    assert [e[3] for e in results.events] == ["upper", "upper", "lower", "lower"]
    assert np.max(np.abs(np.array(times) - expected)) < 1e-9
    assert np.max(np.abs(results["fb.v[0]"] - exact_v(results.time))) < 1e-12
    ends = [0.0] + expected + [6.0]            # v is smooth between the switches
    integral = sum(quad(lambda s: float(exact_v(s)), a, b, epsabs=1e-13, epsrel=0)[0]
                   for a, b in zip(ends, ends[1:]))
    assert abs(results["i.y[0]"][-1] - integral) < 1e-9        # measured 1.7e-14


def test_a_held_discrete_block_in_an_algebraic_loop_is_refused_naming_it():
    class Gain(Block):
        type_name = "test_loop_gain"

        def configure(self):
            self.add_input("u", 1)
            self.add_output("y", 1, depends_on=["u"])

        def outputs(self, m, t, x, u):
            return [[0.5 * u[0][0]]]
    d = diagram(DiscretePI("pi"), Gain("g"), connections=[("pi.u", "g.u"), ("g.y", "pi.y")],
                algebraic_loops="solve")
    with pytest.raises(DiagramError, match="contains block 'pi' .* a discrete block whose "
                                           "outputs are held"):
        check_before_run(d, d.check())


def test_the_monolithic_solver_solves_the_loop_at_the_events_too():
    d = diagram(Sine("r"), Feedback("fb"), Saturation("sat"), Integrator("i"),
                connections=[("r.y", "fb.r"), ("sat.y", "fb.y"), ("fb.v", "sat.u"),
                             ("fb.v", "i.u")], t_end=6.0, algebraic_loops="solve",
                solver="monolithic", rtol=1e-12, atol=1e-14, method="DOP853")
    results = cosim.run(d)
    assert results.summary["status"] == "ok", results.summary.get("message")
    expected = [math.pi / 6, 5 * math.pi / 6, 7 * math.pi / 6, 11 * math.pi / 6]
    assert np.max(np.abs(np.array([e[0] for e in results.events]) - expected)) < 1e-9
