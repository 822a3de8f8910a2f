"""The monolithic reference solver."""
from __future__ import annotations

import math

import numpy as np
import pytest

import cosim
from conftest import DIAGRAMS


def test_adams_and_lsoda_agree_on_figure2():
    overrides = {"simulation.solver": "monolithic", "simulation.t_end": 2.0}
    lsoda = cosim.run(cosim.load(DIAGRAMS / "figure2.yaml", overrides))
    adams = cosim.run(cosim.load(DIAGRAMS / "figure2.yaml",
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
