"""Tunable parameters are run-time values of the compiled loop: one C compile serves every
value of them (the library's cache key is its sources, which hold no parameter values),
with the numbers of a library compiled for each value (tests/system/test_engine_digests.py
checks figure2's, bit for bit, against the digests taken when values were constants)."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

import cosim
from cosim.codegen.toolchain import COMPILES

pytestmark = pytest.mark.needs_cc

SHORT = {"simulation.t_end": 0.5, "simulation.error_estimate": "none",
         "simulation.engine": "compiled"}


def libraries(cache) -> list[str]:
    return sorted(p.name for p in cache.iterdir() if (p / "diagram.so").exists())


def test_a_sweep_over_tunable_parameters_compiles_once(figure2_yaml, tmp_path, monkeypatch):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    before = COMPILES["count"]
    cases = list(itertools.product([0.05, 0.1, 0.2], [0.8, 1.0, 1.3]))      # 9 cases
    finals = []
    for phi, m2 in cases:
        run = cosim.run(cosim.load(figure2_yaml, {**SHORT, "vsc.phi": [phi, phi],
                                                  "plant.m2": m2}))
        assert run.summary["status"] == "ok" and run.summary["engine"] == "compiled"
        finals.append(run["plant.q"][-1])
    assert COMPILES["count"] - before == 1
    assert len(libraries(tmp_path / "cache")) == 1
    assert len({tuple(f) for f in finals}) == len(cases)         # the values did reach C


def test_the_runtime_parameters_give_the_generated_loops_numbers(figure2_yaml, tmp_path,
                                                                 monkeypatch):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    for values in ({"vsc.phi": [0.3, 0.02], "plant.m2": 1.7}, {"estimator.p0": [1.0, 0.5]}):
        compiled = cosim.run(cosim.load(figure2_yaml, {**SHORT, **values}))
        generated = cosim.run(cosim.load(figure2_yaml, {**SHORT, **values,
                                                        "simulation.engine": "generated"}))
        for name in generated.signals:
            assert np.array_equal(compiled[name], generated[name]), (values, name)
    assert len(libraries(tmp_path / "cache")) == 1


def test_a_structural_parameter_makes_a_library_of_its_own(figure2_yaml, tmp_path,
                                                           monkeypatch):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    cosim.run(cosim.load(figure2_yaml, SHORT))
    cosim.run(cosim.load(figure2_yaml, {**SHORT, "vsc.mode": "sgn"}))
    assert len(libraries(tmp_path / "cache")) == 2


@pytest.mark.slow
def test_a_sweep_on_workers_leaves_one_library(figure2_yaml, tmp_path, monkeypatch):
    from cosim.sweep.cases import SweepPlan
    from cosim.sweep.runner import run_sweep
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    plan = SweepPlan(grid=[("vsc.phi", [[0.05, 0.05], [0.1, 0.1]]), ("plant.m2", [0.9, 1.1])])
    summary = run_sweep(figure2_yaml, plan, tmp_path / "sweep", fixed=SHORT, workers=2)
    assert summary.ok == 4
    assert len(libraries(tmp_path / "cache")) == 1     # both workers: the same library
