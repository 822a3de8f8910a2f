"""The monolithic reference solver."""
from __future__ import annotations

import math

import numpy as np
import pytest

import cosim


def test_adams_and_lsoda_agree_on_figure2(figure2_yaml):
    overrides = {"simulation.solver": "monolithic", "simulation.t_end": 2.0}
    lsoda = cosim.run(cosim.load(figure2_yaml, overrides))
    adams = cosim.run(cosim.load(figure2_yaml,
                                 {**overrides, "simulation.method": "adams"}))
    assert adams.summary["status"] == lsoda.summary["status"] == "ok"
    # both at rtol 1e-8: they agree to the level of their tolerances
    assert np.max(np.abs(adams["plant.q"] - lsoda["plant.q"])) < 1e-6


@pytest.mark.parametrize("method", ["LSODA", "adams"])
def test_monolithic_reports_divergence(write_yaml, method):
    path = write_yaml(f"""
        simulation: {{t_end: 5.0, step: 0.01, divergence_bound: 10.0, solver: monolithic,
                      method: {method}}}
        blocks:
          unstable: {{type: state_space, A: [[1.0]], B: [[0.0]], C: [[1.0]], x0: [1.0]}}
          zero: {{type: constant, value: [0.0]}}
        connections:
          - [zero.y, unstable.u]
        """)
    results = cosim.run(cosim.load(path))
    assert results.summary["status"] == "diverged"
    assert results.summary["failed_at"] == pytest.approx(math.log(10.0), abs=0.011)
    assert results.time[-1] < math.log(10.0)
    assert np.allclose(results["unstable.y[0]"], np.exp(results.time), rtol=1e-6)


@pytest.mark.parametrize("method", ["LSODA", "adams"])
def test_a_block_failing_midway_keeps_the_results_so_far(method):
    """dx/dt = sqrt(1 - t) raises past t = 1: status failed, block and time named."""
    from cosim.core.diagram import Diagram
    from cosim.core.settings import SimulationSettings
    from tests.unit.solvers.test_compiled import RootOfOneMinusT

    settings = SimulationSettings(t_end=2.0, step=0.1, solver="monolithic", method=method)
    results = cosim.run(Diagram(settings=settings).add(RootOfOneMinusT("root")))
    assert results.summary["status"] == "failed"
    assert results.summary["block"] == "root"
    assert "math domain error" in results.summary["message"]
    assert 1.0 <= results.summary["failed_at"] < 1.1
    # kept: every grid point before the failure that the solver got to cleanly
    assert 0.9 - 1e-12 <= results.time[-1] <= 1.0 + 1e-12
    # x = (2/3) (1 - (1 - t)^1.5) up to t = 1
    expected = 2.0 / 3.0 * (1.0 - (1.0 - results.time) ** 1.5)
    assert np.allclose(results["root.y[0]"], expected, atol=1e-6)


def test_a_failing_output_without_state_keeps_the_results_so_far():
    from cosim.core.diagram import Diagram
    from cosim.core.settings import SimulationSettings
    from tests.unit.solvers.test_interpreted import Pole

    settings = SimulationSettings(t_end=0.2, step=0.01, solver="monolithic")
    results = cosim.run(Diagram(settings=settings).add(Pole("pole", t_pole=0.05)))
    assert results.summary["status"] == "failed" and results.summary["block"] == "pole"
    assert results.summary["failed_at"] == pytest.approx(0.05)
    assert len(results.time) == 5
