"""An algebraic loop through an FMU: the cube of y = u - y^3 exported as a co-simulation
FMU (our exporter, C compiled) and swapped in; the loop's Jacobian is then by finite
differences, and the solution still Cardano's root."""
from __future__ import annotations

import math

import numpy as np
import pytest

import cosim
from cosim.fmi.exporter.package import export_fmu
from cosim.loading.loader import diagram_from_text

DIAGRAM = """
simulation: {{t_end: 1.0, step: 0.01, coupling: {coupling}, algebraic_loops: solve,
             error_estimate: none}}
blocks:
  u: {{type: sinusoid_trajectory, amplitudes: [[5.0]], frequencies: [[2.0]]}}
  s: {{type: sum, signs: "+-", size: 1}}
  cube: {cube}
connections:
  - [u.qd, s.u1]
  - [cube.y, s.u2]
  - [s.y, cube.u]
"""
NATIVE = "{type: polynomial, coefficients: [0.0, 0.0, 0.0, 1.0]}"


def cubic_root(u: float) -> float:
    q = math.sqrt(u * u / 4 + 1 / 27)
    return math.copysign(abs(u / 2 + q) ** (1 / 3), u / 2 + q) + \
        math.copysign(abs(u / 2 - q) ** (1 / 3), u / 2 - q)


@pytest.fixture(scope="module")
def cube_fmu(tmp_path_factory):
    diagram = diagram_from_text(DIAGRAM.format(coupling="jacobi", cube=NATIVE))
    path = tmp_path_factory.mktemp("fmu") / "cube.fmu"
    return export_fmu(diagram, ["cube"], path, "2", "cs").path


@pytest.mark.needs_cc
@pytest.mark.parametrize("coupling", ["jacobi", "continuous"])
def test_a_loop_through_an_fmu_is_solved_with_finite_differences(cube_fmu, coupling):
    block = (f"{{type: fmu, path: '{cube_fmu}', interface: cs, inputs: {{u: ['cube.u[0]']}}, "
             f"outputs: {{y: ['cube.y[0]']}}}}")
    diagram = diagram_from_text(DIAGRAM.format(coupling=coupling, cube=block))
    wiring = diagram.check()
    from cosim.solvers.algebraic import LOOP
    from cosim.solvers.plan import build_plan, evaluation_steps
    [solver] = [out for _, out, src in evaluation_steps(wiring, build_plan(wiring, None))
                if src is LOOP]
    assert solver.jacobian_kind == "differences"
    results = cosim.run(diagram)
    assert results.summary["status"] == "ok", results.summary.get("message")
    exact = np.array([cubic_root(5.0 * math.sin(2.0 * t)) for t in results.time])
    # at the communication points the whole loop, FMU included, is solved
    assert np.max(np.abs(results["s.y[0]"] - exact)) < 1e-10
    assert np.max(np.abs(results["cube.y[0]"] - exact ** 3)) < 1e-9
