"""The fixed-step master against analytic solutions, and how a run stops."""
from __future__ import annotations

import gzip
import json
import math

import numpy as np
import pytest

import cosim
from cosim.core.block import Block, Param
from cosim.core.block_options import BlockOptions
from cosim.core.diagram import Diagram
from cosim.core.settings import SimulationSettings


class Decay(Block):
    """dx/dt = -rate x (nonlinear-path test block: no linear_model, so RK4 is used)."""

    type_name = "decay"
    params = (Param("rate", "float", default=1.0), Param("x0", "float", default=1.0))

    def configure(self):
        self.add_output("y", 1)
        self.initial_state = [self.p.x0]

    def outputs(self, m, t, x, u):
        return [[x[0]]]

    def derivatives(self, m, t, x, u):
        return [-self.p.rate * x[0]]


class Integrator(Block):
    """dx/dt = u."""

    type_name = "integrator"

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1)
        self.initial_state = [0.0]

    def outputs(self, m, t, x, u):
        return [[x[0]]]

    def derivatives(self, m, t, x, u):
        return [u[0][0]]


class Ramp(Block):
    type_name = "ramp"

    def configure(self):
        self.add_output("y", 1)

    def outputs(self, m, t, x, u):
        return [[t]]


class Pole(Block):
    """y = 1 / (t_pole - t): fails with a division by zero at t_pole."""

    type_name = "pole"
    params = (Param("t_pole", "float"),)

    def configure(self):
        self.add_output("y", 1)

    def outputs(self, m, t, x, u):
        return [[1.0 / (self.p.t_pole - t)]]


def diagram(*blocks, connections=(), **settings) -> Diagram:
    d = Diagram(settings=SimulationSettings(**settings))
    d.add(*blocks)
    for source, target in connections:
        d.connect(source, target)
    return d


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_rk4_is_fourth_order(engine):
    errors = []
    for h in (0.1, 0.05):
        results = cosim.run(diagram(Decay("decay", rate=2.0), t_end=1.0, step=h, engine=engine))
        errors.append(abs(results["decay.y[0]"][-1] - math.exp(-2.0)))
    order = math.log2(errors[0] / errors[1])
    assert 3.8 < order < 4.2, order


def test_substeps_divide_the_rk4_step():
    one = cosim.run(diagram(Decay("decay", rate=2.0), t_end=1.0, step=0.05))
    two = cosim.run(diagram(Decay("decay", rate=2.0), t_end=1.0, step=0.1, substeps=2))
    assert one["decay.y"][-1, 0] == pytest.approx(two["decay.y"][-1, 0], abs=1e-15)


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_jacobi_holds_the_inputs_over_the_step(engine):
    """dx/dt = u with u = t held at t_k: x(t_N) = h^2 N (N - 1) / 2 exactly."""
    h, n = 0.01, 50
    results = cosim.run(diagram(Ramp("ramp"), Integrator("x"), connections=[("ramp.y", "x.u")],
                                t_end=n * h, step=h, engine=engine, coupling="jacobi"))
    assert results["x.y[0]"][-1] == pytest.approx(h * h * n * (n - 1) / 2, abs=1e-14)


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_the_continuous_coupling_evaluates_the_input_at_every_stage(engine):
    """dx/dt = u with u = t evaluated at RK4's stages: x(t) = t^2 / 2, which RK4 integrates
    exactly (to rounding), where holding u would lose h t / 2 (0.0025 here)."""
    h, n = 0.01, 50
    results = cosim.run(diagram(Ramp("ramp"), Integrator("x"), connections=[("ramp.y", "x.u")],
                                t_end=n * h, step=h, engine=engine))
    assert results.summary["coupling"] == "continuous"
    assert results["x.y[0]"][-1] == pytest.approx((n * h) ** 2 / 2, abs=1e-14)


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_a_sampled_block_holds_its_input_between_its_instants(engine):
    """The integrator sampled every 3 steps from step 1 (t = 0.01): it reads u = t at
    t_j = 0.01 + 0.03 j and integrates it held over 0.03 s, so at t = 0.31 s
    x = 0.03 (0.01 + 0.04 + ... + 0.28) exactly; its output changes only at its instants."""
    h = 0.01
    d = diagram(Ramp("ramp"), Integrator("x"), connections=[("ramp.y", "x.u")],
                t_end=0.35, step=h, engine=engine)
    d.options["x"] = BlockOptions(sample_time=0.03, sample_offset=0.01)
    results = cosim.run(d)
    y = results["x.y[0]"]
    instants = [0.01 + 0.03 * j for j in range(12) if 0.01 + 0.03 * j < 0.3501]
    k_of = {round(t / h) for t in instants}
    for k in range(1, len(y)):
        if k not in k_of:
            assert y[k] == y[k - 1], k          # held between instants
    expected = 0.03 * sum(0.01 + 0.03 * j for j in range(10))
    assert y[31] == pytest.approx(expected, abs=1e-14)


def test_time_grid_is_computed_from_the_step_index():
    results = cosim.run(diagram(Ramp("ramp"), t_start=0.1, t_end=0.4, step=0.001))
    assert len(results.time) == 301
    assert np.array_equal(results.time, 0.1 + 0.001 * np.arange(301))
    assert np.array_equal(results["ramp.y[0]"], results.time)


def test_gauss_seidel_uses_new_outputs_of_blocks_advanced_before():
    blocks = lambda: (Ramp("ramp"), Integrator("a"), Integrator("b"))
    wires = [("ramp.y", "a.u"), ("a.y", "b.u")]
    h = 0.1
    jacobi = cosim.run(diagram(*blocks(), connections=wires, t_end=2 * h, step=h,
                               coupling="jacobi"))
    seidel = cosim.run(diagram(*blocks(), connections=wires, t_end=2 * h, step=h,
                               coupling="gauss-seidel"))
    # a(h) = 0 (u = t held at 0), a(2h) = h^2; b sees a's value at t_k (Jacobi) or t_k+1
    assert jacobi["b.y[0]"][-1] == pytest.approx(0.0, abs=1e-15)
    assert seidel["b.y[0]"][-1] == pytest.approx(h * h * h, abs=1e-15)


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_divergence_stops_the_run_and_keeps_results(engine):
    d = diagram(Decay("grow", rate=-1.0), t_end=5.0, step=0.01, divergence_bound=10.0,
                engine=engine)
    results = cosim.run(d)
    assert results.summary["status"] == "diverged"
    assert results.summary["block"] == "grow"
    crossing = math.log(10.0)
    assert results.summary["failed_at"] == pytest.approx(crossing, abs=0.011)
    assert results.time[-1] < crossing and len(results.time) > 200
    assert "divergence bound 10" in results.summary["message"]


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_nan_state_is_divergence(engine):
    class Poison(Decay):
        def derivatives(self, m, t, x, u):
            return [x[0] * float("nan")]
    results = cosim.run(diagram(Poison("poison"), t_end=1.0, step=0.1, engine=engine))
    assert results.summary["engine"] == engine
    assert results.summary["status"] == "diverged"
    assert "NaN" in results.summary["message"]


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_failure_midway_names_block_and_time(engine):
    results = cosim.run(diagram(Pole("pole", t_pole=0.05), t_end=0.2, step=0.01, engine=engine))
    assert results.summary["status"] == "failed"
    assert results.summary["block"] == "pole"
    assert results.summary["failed_at"] == pytest.approx(0.05)
    assert "ZeroDivisionError" in results.summary["message"]
    assert len(results.time) == 5


def test_cli_exit_codes_for_divergence_and_failure(cli, write_yaml, tmp_path):
    path = write_yaml("""
        simulation: {t_end: 5.0, step: 0.01, divergence_bound: 10.0}
        blocks:
          unstable: {type: state_space, A: [[1.0]], B: [[0.0]], C: [[1.0]], x0: [1.0]}
          zero: {type: constant, value: [0.0]}
        connections:
          - [zero.y, unstable.u]
        """)
    code, out, err = cli("run", path, "--out", tmp_path / "out")
    assert code == 3
    assert "diverged" in err and "unstable" in err and len(err.strip().splitlines()) == 1
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "diverged"
    rows = gzip.open(tmp_path / "out" / "results.csv.gz", "rt").read().strip().splitlines()
    assert 200 < len(rows) < 240          # header + samples up to t = ln 10


def test_generated_loop_gives_the_interpreted_masters_numbers(figure2_yaml):
    generated = cosim.run(cosim.load(figure2_yaml, {"simulation.t_end": 1.0}))
    interpreted = cosim.run(cosim.load(figure2_yaml, {
        "simulation.t_end": 1.0, "simulation.engine": "interpreted"}))
    assert generated.summary["engine"] == "generated"
    assert interpreted.summary["engine"] == "interpreted"
    for name in generated.signals:
        # the same floating-point operations in the same order: identical, not just close
        assert np.array_equal(generated[name], interpreted[name]), name


MULTIRATE = """
simulation: {t_end: 1.0, step: 0.01, substeps: 2, error_estimate: none, engine: ENGINE}
blocks:
  wave: {type: sinusoid_trajectory, amplitudes: [[1.0]], frequencies: [[3.0]]}
  fast: {type: transfer_function, cutoff: 5.0, sample_time: 0.02}
  slow: {type: gain, k: [2.0], sample_time: 0.06, sample_offset: 0.03}
  sum: {type: sum, signs: "+-", size: 1}
  plant: {type: transfer_function, cutoff: 2.0}
connections:
  - [wave.qd, fast.u]
  - [fast.y, sum.u1]
  - [plant.y, slow.u]
  - [slow.y, sum.u2]
  - [sum.y, plant.u]
"""


def test_multirate_sampled_blocks_are_the_same_in_both_python_engines():
    """Two rates (20 ms from 0, 60 ms from 30 ms) on a 10 ms step with 2 substeps, a sampled
    linear block (exact ZOH over its period) and a sampled gain: the generated loop and
    the interpreted master compute the same numbers, and each sampled output changes only
    at its instants."""
    runs = {engine: cosim.run(cosim.diagram_from_text(MULTIRATE.replace("ENGINE", engine)))
            for engine in ("generated", "interpreted")}
    assert runs["generated"].summary["engine"] == "generated"
    for name in ("fast.y", "slow.y", "plant.y"):
        assert np.array_equal(runs["generated"][name], runs["interpreted"][name]), name
    k = np.arange(len(runs["interpreted"].time))
    for name, period, offset in (("fast.y", 2, 0), ("slow.y", 6, 3)):
        y = runs["interpreted"][name][:, 0]
        instants = (k >= offset) & ((k - offset) % period == 0)
        changes = np.flatnonzero(np.diff(y) != 0) + 1
        assert set(changes) <= set(np.flatnonzero(instants)), name
        assert len(changes) > 5, name


def test_a_sampled_block_integrated_by_rk4_leaves_the_system_step_alone():
    """A sampled block without a linear model is advanced by RK4 over its period: its
    coefficients (for 3 h) must not replace the continuous system's (for h). A clock
    dx/dt = 1 next to it reads 1 at 1 s in both engines (it read 2 when they clashed)."""
    def clocked(engine):
        d = diagram(Ramp("ramp"), Integrator("sampled"), Ramp("one"), Integrator("clock"),
                    connections=[("ramp.y", "sampled.u"), ("one.y", "clock.u")],
                    t_end=1.0, step=0.01, engine=engine, error_estimate="none")
        d.options["sampled"] = BlockOptions(sample_time=0.03)
        return cosim.run(d)
    runs = {engine: clocked(engine) for engine in ("generated", "interpreted")}
    for results in runs.values():
        assert results["clock.y[0]"][-1] == pytest.approx(0.5, abs=1e-12)   # int_0^1 t dt
    assert np.array_equal(runs["generated"]["sampled.y"], runs["interpreted"]["sampled.y"])
    assert np.array_equal(runs["generated"]["clock.y"], runs["interpreted"]["clock.y"])
