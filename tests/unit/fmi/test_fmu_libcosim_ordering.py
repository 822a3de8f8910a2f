"""libcosim's ordering (``output_dependencies: none``) with libcosim's initialization.

libcosim reads a co-simulation FMU's outputs at a point before that point's inputs are set,
and before the first point passes the initial values along the connections (one round per
simulator, cosim.solvers.initial_values). Two quirks_cs FMUs in a chain (y = k u + x,
x' = u, k = 1), listed downstream first so that one pass in the diagram's order would not
reach the second: the closed form of libcosim's algorithm, on every engine.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cosim
from tests.fmu_helpers import build_fmu, compiler

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler")]

H, STEPS = 0.1, 10


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("libcosim_order")
    build_fmu("quirks_cs", folder)
    return folder


def chain(folder: Path, dependencies: str, engine: str) -> cosim.Results:
    path = folder / f"chain_{dependencies}_{engine}.yaml"
    path.write_text(f"""\
simulation: {{t_end: {H * STEPS}, step: {H}, coupling: jacobi, error_estimate: none,
             engine: {engine}}}
blocks:
  second: {{type: fmu, path: quirks_cs.fmu, output_dependencies: {dependencies}}}
  first: {{type: fmu, path: quirks_cs.fmu, output_dependencies: {dependencies}}}
  src: {{type: constant, value: [1.0]}}
connections:
  - [src.y, first.u]
  - [first.y, second.u]
""")
    run = cosim.run(cosim.load(path))
    assert run.summary["status"] == "ok", run.summary.get("message")
    assert run.summary["engine"] == engine
    return run


def libcosim_closed_form() -> tuple[np.ndarray, np.ndarray]:
    """libcosim's fixed-step algorithm on the chain: initialization propagates u = 1 to
    y1 = 1 and y2 = y1 = 1; each step sets the inputs transferred at its start, steps
    (x += h u), reads y = u + x, then transfers."""
    u1, x1, x2 = 1.0, 0.0, 0.0
    y1 = u1 + x1
    u2 = y1
    y2 = u2 + x2
    first, second = [y1], [y2]
    for _ in range(STEPS):
        x1 += H * u1
        x2 += H * u2
        y1, y2 = u1 + x1, u2 + x2
        u2 = y1                                  # transferred after the step
        first.append(y1)
        second.append(y2)
    return np.array(first), np.array(second)


@pytest.mark.parametrize("engine", ["interpreted", "generated"])
def test_none_passes_the_initial_values_along_then_reads_before_the_inputs(folder, engine):
    run = chain(folder, "none", engine)
    first, second = libcosim_closed_form()
    assert run["first.y"][0, 0] == 1.0 and run["second.y"][0, 0] == 1.0   # propagated
    assert np.allclose(run["first.y"][:, 0], first, atol=1e-12, rtol=0)
    assert np.allclose(run["second.y"][:, 0], second, atol=1e-12, rtol=0)


def test_the_declared_ordering_differs_from_libcosims(folder):
    """The declared ordering reads y2 with the point's own y1: y2(t) = y1(t) + x2(t)."""
    run = chain(folder, "declared", "interpreted")
    _, second = libcosim_closed_form()
    assert np.max(np.abs(run["second.y"][:, 0] - second)) > 0.5 * H * H
    assert np.allclose(run["second.y"][:, 0], run["first.y"][:, 0]
                       + np.concatenate([[0.0], np.cumsum(H * run["first.y"][:-1, 0])]),
                       atol=1e-12)
