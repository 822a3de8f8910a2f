"""Algebraic loops solved by Newton iteration (simulation.algebraic_loops: solve): checked
against analytic solutions, inside a dynamic system, and failing clearly without one."""
from __future__ import annotations

import math

import numpy as np
import pytest

import blocks
import cosim
from cosim.core.errors import DiagramError
from cosim.solvers.algebraic import LOOP
from cosim.solvers.plan import build_plan, evaluation_steps
from cosim.solvers.run import choose_engine
from tests.helper_blocks import CubeInPython


def cubic_root(u: float) -> float:
    """The real root of y^3 + y = u (Cardano; one real root since the cubic is monotone)."""
    q = math.sqrt(u * u / 4 + 1 / 27)
    return math.copysign(abs(u / 2 + q) ** (1 / 3), u / 2 + q) + \
        math.copysign(abs(u / 2 - q) ** (1 / 3), u / 2 - q)


def cubic_loop(source, traced: bool = True, **settings) -> cosim.Diagram:
    """y = u - y^3 : the sum s = u - cube(s), the cube a polynomial (traced) or Python."""
    d = cosim.Diagram()
    cube = (blocks.Polynomial("cube", coefficients=[0.0, 0.0, 0.0, 1.0]) if traced
            else CubeInPython("cube"))
    d.add(source, blocks.Sum("s", signs="+-", size=1), cube)
    d.connect(f"{source.name}.{source.output_ports[0].name}", "s.u1")
    d.connect("cube.y", "s.u2")
    d.connect("s.y", "cube.u")
    d.settings.algebraic_loops = "solve"
    d.settings.error_estimate = "none"
    for key, value in settings.items():
        setattr(d.settings, key, value)
    return d


def loop_solver(d: cosim.Diagram):
    """The LoopSolver of the diagram's only loop."""
    wiring = d.check()
    [solver] = [out for _, out, src in evaluation_steps(wiring, build_plan(wiring, None))
                if src is LOOP]
    return solver


def sine(amplitude: float, w: float = 1.0) -> blocks.SinusoidTrajectory:
    return blocks.SinusoidTrajectory("u", amplitudes=[[amplitude]], frequencies=[[w]])


@pytest.mark.parametrize("traced", [True, False], ids=["traced-jacobian", "differences"])
def test_a_cubic_loop_matches_cardano_at_every_point(traced):
    d = cubic_loop(sine(5.0, 2.0), traced, t_end=3.0, step=0.01)
    assert loop_solver(d).jacobian_kind == ("traced" if traced else "differences")
    results = cosim.run(d)
    assert results.summary["status"] == "ok"
    assert results.summary["engine"] == "interpreted"
    u = 5.0 * np.sin(2.0 * results.time)
    exact = np.array([cubic_root(v) for v in u])
    assert np.max(np.abs(results["s.y[0]"] - exact)) < 1e-12
    assert np.max(np.abs(results["cube.y[0]"] - exact ** 3)) < 1e-11
    # the loop is really nonlinear over the run: y^3 is not small against y
    assert np.max(np.abs(exact)) > 1.5


@pytest.mark.parametrize("u, y", [(2.0, 1.0), (10.0, 2.0), (-30.0, -3.0), (0.0, 0.0)])
def test_a_cubic_loop_with_a_constant_input(u, y):
    results = cosim.run(cubic_loop(blocks.Constant("u", value=[u]), t_end=0.01, step=0.01))
    assert results["s.y[0]"].tolist() == pytest.approx([y, y], abs=1e-13)


def test_the_traced_jacobian_is_the_derivative_of_the_loop():
    """At y = (s, c): g(s, c) = (u - c, s^3), so dg/dy = [[0, -1], [3 s^2, 0]]."""
    d = cubic_loop(blocks.Constant("u", value=[2.0]))
    solver = loop_solver(d)
    wiring = d.check()
    values = [[[2.0]], [[0.0]], [[0.0]]]
    x = [list(b.initial_state) for b in wiring.blocks]
    jacobian = solver.jacobian(cosim.core.mathops.FLOAT_MATH, 0.0, x, values, [1.5, 0.7], None)
    assert jacobian == [[0.0, -1.0], [3 * 1.5 ** 2, 0.0]]


@pytest.mark.parametrize("k", [2.0, 1e3, -0.5])
def test_a_linear_loop_is_u_over_one_plus_k(k):
    """y = u - k y  ->  y = u / (1 + k); Newton with the exact Jacobian: one step and the
    check that the next one is negligible."""
    d = cosim.Diagram()
    d.add(blocks.Constant("u", value=[3.0]), blocks.Sum("s", signs="+-", size=1),
          blocks.Gain("k", k=[k]))
    d.connect("u.y", "s.u1")
    d.connect("k.y", "s.u2")
    d.connect("s.y", "k.u")
    d.settings.algebraic_loops, d.settings.t_end, d.settings.step = "solve", 0.02, 0.01
    results = cosim.run(d)
    assert results["s.y[0]"] == pytest.approx(3.0 / (1 + k), rel=1e-13)
    solver = loop_solver(d)
    solver(cosim.core.mathops.FLOAT_MATH, 0.0, [[], [], []], [[[3.0]], [[0.0]], [[0.0]]],
           [[], [[0.0], [0.0]], [[0.0]]])
    assert solver.iterations == 2


@pytest.mark.parametrize("coupling", ["jacobi", "gauss-seidel", "continuous"])
def test_every_coupling_and_the_monolithic_solver_solve_the_loop(coupling):
    d = cubic_loop(sine(5.0, 2.0), coupling=coupling, t_end=1.0, step=0.01)
    results = cosim.run(d)
    exact = np.array([cubic_root(5.0 * math.sin(2.0 * t)) for t in results.time])
    assert np.max(np.abs(results["s.y[0]"] - exact)) < 1e-12
    d = cubic_loop(sine(5.0, 2.0), solver="monolithic", t_end=1.0, step=0.01)
    results = cosim.run(d)
    assert np.max(np.abs(results["s.y[0]"] - exact)) < 1e-12


def plant_with_loop(**settings) -> cosim.Diagram:
    """dx/dt = -z with z + z^3 = x (a static nonlinear loop inside the feedback), x(0) = 2.

    With x = z + z^3: (1 + 3 z^2) dz/dt = -z, so ln z + 1.5 z^2 + t = 1.5 (z(0) = 1)."""
    d = cosim.Diagram()
    d.add(blocks.StateSpace("plant", A=[[0.0]], B=[[-1.0]], C=[[1.0]], x0=[2.0]),
          blocks.Sum("z", signs="+-", size=1),
          blocks.Polynomial("cube", coefficients=[0.0, 0.0, 0.0, 1.0]))
    d.connect("plant.y", "z.u1")
    d.connect("cube.y", "z.u2")
    d.connect("z.y", "cube.u")
    d.connect("z.y", "plant.u")
    d.settings.algebraic_loops = "solve"
    d.settings.error_estimate = "none"
    d.settings.t_end, d.settings.step = 2.0, 0.01
    for key, value in settings.items():
        setattr(d.settings, key, value)
    return d


def invariant(results) -> np.ndarray:
    z = results["z.y[0]"]
    return np.log(z) + 1.5 * z ** 2 + results.time - 1.5


def test_a_plant_with_a_loop_in_its_feedback_keeps_the_analytic_invariant():
    continuous = cosim.run(plant_with_loop())
    assert continuous.summary["status"] == "ok"
    z = continuous["z.y[0]"]
    assert z[-1] < 0.5                                  # it moved: the check is not trivial
    assert np.max(np.abs(invariant(continuous))) < 1e-8  # RK4 at 10 ms
    jacobi = cosim.run(plant_with_loop(coupling="jacobi"))
    # held inputs: first order, far less accurate than the continuous coupling
    assert np.max(np.abs(invariant(jacobi))) > 100 * np.max(np.abs(invariant(continuous)))
    monolithic = cosim.run(plant_with_loop(solver="monolithic", rtol=1e-11, atol=1e-13))
    assert np.max(np.abs(invariant(monolithic))) < 1e-8
    assert np.max(np.abs(monolithic["z.y[0]"] - z)) < 1e-8


def self_loop(coefficients, **settings) -> cosim.Diagram:
    """y = p(y) for the polynomial p: a block fed back into itself."""
    d = cosim.Diagram()
    d.add(blocks.Gain("lead", k=[1.0]), blocks.Polynomial("p", coefficients=coefficients))
    d.connect("p.y", "p.u")
    d.connect("p.y", "lead.u")
    d.settings.algebraic_loops, d.settings.t_end, d.settings.step = "solve", 0.1, 0.01
    for key, value in settings.items():
        setattr(d.settings, key, value)
    return d


def test_a_loop_without_solution_fails_naming_the_loop_and_the_time():
    """y = 1 + y: the Jacobian 1 - 1 is singular."""
    results = cosim.run(self_loop([1.0, 1.0]))
    summary = results.summary
    assert summary["status"] == "failed"
    assert summary["failed_at"] == 0.0 and summary["block"] == "p"
    assert "t = 0 s: algebraic loop through blocks p (p.y) not solved: its Jacobian is " \
           "singular" in summary["message"]


def test_a_loop_whose_newton_iteration_wanders_fails_after_the_iteration_limit():
    """y = 2 + 0.3 y + y^2 has no real solution (|y - p(y)| >= 1.8775 for every y):
    Newton never settles, and the message gives the residual where it stopped."""
    summary = cosim.run(self_loop([2.0, 0.3, 1.0])).summary
    assert summary["status"] == "failed" and summary["failed_at"] == 0.0
    assert "not solved: Newton iteration did not converge in 50 iterations (|residual| 1.88" \
        in summary["message"]


def test_a_loop_that_loses_its_solution_fails_when_it_does():
    """y = u - y^2 with u = 0.2 - t: real roots while u >= -1/4, that is t <= 0.45."""
    d = cosim.Diagram()
    d.add(blocks.StateSpace("ramp", A=[[0.0]], B=[[1.0]], C=[[1.0]], x0=[0.2]),
          blocks.Constant("slope", value=[-1.0]), blocks.Sum("s", signs="+-", size=1),
          blocks.Polynomial("square", coefficients=[0.0, 0.0, 1.0]))
    d.connect("slope.y", "ramp.u")
    d.connect("ramp.y", "s.u1")
    d.connect("square.y", "s.u2")
    d.connect("s.y", "square.u")
    d.settings.algebraic_loops, d.settings.t_end, d.settings.step = "solve", 1.0, 0.01
    d.settings.error_estimate = "none"
    results = cosim.run(d)
    summary = results.summary
    assert summary["status"] == "failed"
    assert 0.45 <= summary["failed_at"] <= 0.46, summary
    assert summary["block"] == "s, square"
    assert "algebraic loop through blocks s, square (s.y, square.y) not solved" \
        in summary["message"]
    # at the fold the two roots meet: the message says so rather than "no solution"
    assert "the loop's Jacobian is nearly singular there (two solutions meet, or the " \
           "solution ends)" in summary["message"]
    # up to then, the root that starts at y(0) = (-1 + sqrt(1.8)) / 2
    u = 0.2 - results.time
    assert np.max(np.abs(results["s.y[0]"] - (-1 + np.sqrt(1 + 4 * u)) / 2)) < 1e-7


def test_loops_run_on_the_interpreted_engine_and_refuse_the_others():
    d = cubic_loop(blocks.Constant("u", value=[2.0]))
    choice = choose_engine(d, d.check())
    assert choice.engine == "interpreted"
    assert "solves the algebraic loop through blocks s, cube" in choice.reason
    for engine in ("generated", "compiled"):
        d.settings.engine = engine
        with pytest.raises(DiagramError, match=f"engine: {engine} does not solve algebraic "
                                               f"loops.*loop through blocks s, cube"):
            choose_engine(d, d.check())


def test_a_sampled_block_inside_a_loop_is_refused():
    d = cubic_loop(blocks.Constant("u", value=[2.0]))
    d.options["cube"] = cosim.core.block_options.BlockOptions(sample_time=0.01)
    with pytest.raises(DiagramError, match="block 'cube' has a sample_time but is inside"):
        d.check()


def test_the_small_linear_solve_pivots_and_finds_singular_matrices():
    from cosim.solvers.algebraic import solve_linear
    matrix = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]]     # needs a row swap
    x = solve_linear(matrix, [5.0, 3.0, 6.0])
    assert x == pytest.approx(np.linalg.solve(np.array(matrix), [5.0, 3.0, 6.0]), rel=1e-14)
    assert solve_linear([[1.0, 2.0], [2.0, 4.0]], [1.0, 2.0]) is None
    assert solve_linear([[0.0]], [1.0]) is None
    assert solve_linear([[4.0]], [2.0]) == [0.5]


@pytest.mark.parametrize("n", [1, 2, 3, 5])
def test_the_small_linear_solve_agrees_with_numpy(n):
    from cosim.solvers.algebraic import solve_linear
    rng = np.random.default_rng(n)
    matrix = rng.normal(size=(n, n)) + 3 * np.eye(n)
    rhs = rng.normal(size=n)
    assert solve_linear(matrix.tolist(), rhs.tolist()) == \
        pytest.approx(np.linalg.solve(matrix, rhs), rel=1e-12, abs=1e-14)
    singular = matrix.copy()
    singular[-1] = singular[0] * 2.0 if n > 1 else 0.0
    assert solve_linear(singular.tolist(), rhs.tolist()) is None
