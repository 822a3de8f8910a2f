"""Compiled runs: the whole loop in generated C gives the master's numbers."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.core.block import Block
from cosim.core.diagram import Diagram
from cosim.core.settings import SimulationSettings
from cosim.solvers import compiled

pytestmark = pytest.mark.needs_cc        # every test compiles a diagram's loop in C


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_compiled_equals_the_interpreted_master(figure2_yaml, cache):
    overrides = {"simulation.t_end": 2.0}
    interpreted = cosim.run(cosim.load(figure2_yaml,
                                       {**overrides, "simulation.engine": "interpreted"}))
    fast = cosim.run(cosim.load(figure2_yaml, {**overrides, "simulation.engine": "compiled"}))
    assert fast.summary["engine"] == "compiled" and fast.summary["status"] == "ok"
    for name in interpreted.signals:
        assert np.max(np.abs(fast[name] - interpreted[name])) <= 1e-10, name


def test_second_run_reuses_the_cached_library(figure2_yaml, cache, monkeypatch):
    diagram = lambda: cosim.load(figure2_yaml, {"simulation.t_end": 0.1,
                                                "simulation.engine": "compiled"})
    cosim.run(diagram())
    libraries = list(cache.rglob("diagram.so"))
    assert len(libraries) == 1

    def no_compiler(*args, **kwargs):
        raise AssertionError("recompiled")
    monkeypatch.setattr(compiled, "compile_shared_library", no_compiler)
    assert cosim.run(diagram()).summary["status"] == "ok"
    # a changed tunable parameter is a run-time value of the same program (issue 26) ...
    assert cosim.run(cosim.load(figure2_yaml, {"simulation.t_end": 0.1,
                                               "simulation.engine": "compiled",
                                               "vsc.phi": 10})).summary["status"] == "ok"
    # ... a structural one a different program
    monkeypatch.undo()
    monkeypatch.setenv("COSIM_CACHE", str(cache))
    cosim.run(cosim.load(figure2_yaml, {"simulation.t_end": 0.1,
                                        "simulation.engine": "compiled",
                                        "vsc.mode": "sgn"}))
    assert len(list(cache.rglob("diagram.so"))) == 2


def test_compiled_run_reports_divergence(cache, write_yaml):
    path = write_yaml("""
        simulation: {t_end: 5.0, step: 0.01, divergence_bound: 10.0, engine: compiled}
        blocks:
          unstable: {type: state_space, A: [[1.0]], B: [[0.0]], C: [[1.0]], x0: [1.0]}
          zero: {type: constant, value: [0.0]}
        connections:
          - [zero.y, unstable.u]
        """)
    results = cosim.run(cosim.load(path))
    assert results.summary["status"] == "diverged"
    assert results.summary["block"] == "unstable"
    assert results.summary["failed_at"] == pytest.approx(np.log(10.0), abs=0.011)


def test_cli_compiled_flag(figure2_yaml, cache, cli, tmp_path):
    code, out, err = cli("run", figure2_yaml, "--compiled", "--out", tmp_path,
                         "--set", "simulation.t_end=0.5")
    assert code == 0, err
    assert "(cosim, compiled engine)" in out


class RootOfOneMinusT(Block):
    """dx/dt = sqrt(1 - t): Python raises past t = 1, C computes NaN."""

    type_name = "root"

    def configure(self):
        self.add_output("y", 1)
        self.initial_state = [0.0]

    def outputs(self, m, t, x, u):
        return [[x[0]]]

    def derivatives(self, m, t, x, u):
        return [m.sqrt(1.0 - t)]


def test_a_block_failing_in_c_is_named_by_redoing_the_step_in_python(cache):
    """C sees NaN; the run is reported as the block's failure with its time, as in Python."""
    def run(**settings):
        d = Diagram(settings=SimulationSettings(t_end=2.0, step=0.1, **settings))
        return cosim.run(d.add(RootOfOneMinusT("root")))
    python, c = run(), run(engine="compiled")
    assert python.summary["status"] == c.summary["status"] == "failed"
    assert c.summary["block"] == python.summary["block"] == "root"
    assert c.summary["failed_at"] == pytest.approx(python.summary["failed_at"])
    assert c.summary["failed_at"] == pytest.approx(1.05)   # the stage at t_k + h/2 past 1
    assert "math domain error" in c.summary["message"]
    assert np.array_equal(c["root.y"], python["root.y"])


def test_a_signal_during_c_code_is_held_and_handed_back_not_raised():
    """Ctrl-C (and SIGTERM, under the command line's handler) while the C loop runs: the
    loop is not cut short, and the interrupt comes back as a value, so the run keeps its
    records and ends with status interrupted."""
    import signal

    from cosim.cli.common import raise_terminated
    from cosim.core.errors import Terminated
    from cosim.solvers.compiled import signals_held

    previous = signal.signal(signal.SIGTERM, raise_terminated)
    try:
        for sent, kind in ((signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, Terminated)):
            after = []
            with signals_held() as caught:
                signal.raise_signal(sent)          # to this thread, as the C loop runs
                after.append("the body went on")
            assert after == ["the body went on"]
            assert len(caught) == 1 and type(caught[0]) is kind
    finally:
        signal.signal(signal.SIGTERM, previous)
