"""Hybrid diagrams on the compiled engine (cosim.solvers.compiled_hybrid): one library per
structure (parameters, initial discrete states, step, sample periods, time-event times and
t_end are run-time values), each value giving the generated engine's numbers; events.csv
and the two rows per event written from the C loop's records."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.codegen.toolchain import COMPILES

pytestmark = pytest.mark.needs_cc

#: a step (a time event) and a unit delay (a discrete state) into integrators
DIAGRAM = """simulation: {t_end: 1.0, step: 0.01, error_estimate: none}
blocks:
  s: {type: step, time: 0.2503, initial: 0.5, final: 2.0}
  i: {type: integrator}
  z: {type: unit_delay, sample_time: 0.1, initial: 0.3}
  j: {type: integrator}
connections: [[s.y, i.u], [i.y, z.u], [z.y, j.u]]
"""


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One compiled-library cache for this module's tests (each library compiled once)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("COSIM_CACHE", str(tmp_path_factory.mktemp("cache")))
        yield


def run(overrides: dict, engine: str):
    return cosim.run(cosim.diagram_from_text(DIAGRAM, overrides={
        **overrides, "simulation.engine": engine}))


CASES = [{}, {"s.time": 0.31, "s.final": -1.0}, {"z.initial": -2.0},
         {"simulation.step": 0.005, "simulation.t_end": 0.7},
         {"z.sample_time": 0.07, "s.time": 0.0503}, {"simulation.record_every": 7, "simulation.t_end": 0.9}]


@pytest.mark.slow
def test_one_library_serves_every_value_with_the_generated_engines_numbers(tmp_path,
                                                                         monkeypatch):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    before = COMPILES["count"]
    finals = set()
    for overrides in CASES:
        compiled, generated = run(overrides, "compiled"), run(overrides, "generated")
        assert compiled.summary["engine"] == "compiled", overrides
        assert np.array_equal(compiled.time, generated.time), overrides
        for name in generated.signals:
            assert np.array_equal(compiled[name], generated[name]), (overrides, name)
        assert compiled.events == generated.events, overrides
        finals.add(float(compiled["j.y"][-1, 0]))
    assert COMPILES["count"] - before == 1
    assert len(finals) == len(CASES)                     # the values did reach C


def test_the_step_is_seen_at_its_own_time_with_a_row_before_and_after(cache):
    results = run({}, "compiled")
    rows = np.flatnonzero(results.time == 0.2503)
    assert len(rows) == 2
    assert list(results["s.y"][rows, 0]) == [0.5, 2.0]
    assert results.events == [(0.2503, "s", "time", "next_time_event")]


def test_the_command_line_writes_events_csv_from_the_compiled_run(cache, tmp_path):
    from cosim.cli.main import main
    path = tmp_path / "d.yaml"
    path.write_text(DIAGRAM.replace("error_estimate: none", "error_estimate: none, "
                                                            "engine: compiled"))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    lines = (tmp_path / "out" / "events.csv").read_text().splitlines()
    assert len(lines) == 2 and "0.2503" in lines[1] and "next_time_event" in lines[1]


def test_a_diverging_state_is_the_generated_engines_divergence(cache):
    text = """simulation: {t_end: 5.0, step: 0.01, divergence_bound: 10.0, error_estimate: none}
blocks:
  s: {type: step, time: 0.2503, initial: 0.5, final: 2.0}
  unstable: {type: state_space, A: [[1.0]], B: [[1.0]], C: [[1.0]], x0: [1.0]}
connections: [[s.y, unstable.u]]
"""
    compiled, generated = (cosim.run(cosim.diagram_from_text(text, overrides={
        "simulation.engine": engine})) for engine in ("compiled", "generated"))
    assert compiled.summary["status"] == "diverged"
    assert compiled.summary["message"] == generated.summary["message"]
    assert "block 'unstable', t = 1.51 s" in compiled.summary["message"]
    assert np.array_equal(compiled["unstable.y"], generated["unstable.y"])


def test_too_many_time_events_to_tabulate_say_so_for_the_compiled_engine(cache):
    from cosim.core.errors import ExportError
    text = """simulation: {t_end: 100.0, step: 0.01, error_estimate: none, engine: compiled}
blocks:
  p: {type: pulse, amplitude: 3.0, period: 0.0003, duty: 0.37}
  i: {type: integrator}
connections: [[p.y, i.u]]
"""
    with pytest.raises(ExportError, match="block 'p': more than 100000 time events .* for "
                                          "the compiled engine .*engine: generated"):
        cosim.run(cosim.diagram_from_text(text))


def test_an_algebraic_loop_beside_a_hybrid_block_is_refused_before_any_work():
    from cosim.core.errors import DiagramError
    text = """simulation: {t_end: 1.0, step: 0.01, error_estimate: none, engine: compiled,
             algebraic_loops: solve}
blocks:
  s: {type: step, time: 0.2503}
  add: {type: sum, signs: "+-", size: 1}
  half: {type: gain, k: 0.5}
connections: [[s.y, add.u1], [add.y, half.u], [half.y, add.u2]]
"""
    with pytest.raises(DiagramError, match="engine: compiled runs a hybrid diagram .*algebraic"):
        cosim.run(cosim.diagram_from_text(text))
