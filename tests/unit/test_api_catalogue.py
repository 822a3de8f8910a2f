"""The catalogue of faults through the Python API: what ``cosim.run`` and ``cosim.load`` do
with a path, a mapping, settings changed in code, a block that raises midway and an
interrupt. Every error raised is a ``cosim.CosimError``; a failure midway is a status."""
from __future__ import annotations

import math

import numpy as np
import pytest

import blocks
import cosim
from tests.helper_blocks import RaisesAt

SMALL = {
    "simulation": {"t_end": 0.5, "step": 0.001},
    "blocks": {"one": {"type": "constant", "value": [1.0]},
               "lag": {"type": "transfer_function", "cutoff": 10.0, "size": 1}},
    "connections": [["one.y", "lag.u"]],
}


def chain(error: str = "RuntimeError", at: float = 0.25) -> cosim.Diagram:
    """one -> raises_at -> lag, 0.5 s at 1 ms; the middle block raises ``error`` from ``at``."""
    diagram = cosim.Diagram()
    diagram.add(blocks.Constant("one", value=[1.0]), RaisesAt("bad", at=at, error=error),
                blocks.TransferFunction("lag", cutoff=10.0))
    diagram.connect("one.y", "bad.u").connect("bad.y", "lag.u")
    diagram.settings.t_end = 0.5
    return diagram


def test_run_accepts_a_path_with_overrides(figure2_yaml):
    results = cosim.run(figure2_yaml, {"simulation.t_end": 1e-1})
    assert results.status == "ok" and len(results.time) == 101
    assert cosim.run(str(figure2_yaml), {"simulation.t_end": 0.01}).summary["steps"] == 10


@pytest.mark.parametrize("value", [3, None, {"blocks": {}}])
def test_run_of_something_else_is_a_cosim_error(value):
    with pytest.raises(cosim.DiagramError, match="cosim.run expects a Diagram or the path"):
        cosim.run(value)


def test_load_accepts_a_mapping_and_refuses_other_things():
    diagram = cosim.load(SMALL, {"lag.cutoff": "1e1"})
    assert diagram.blocks["lag"].p.cutoff == 10.0
    assert cosim.run(diagram)["lag.y"].shape == (501, 1)
    with pytest.raises(cosim.DiagramError, match="cosim.load expects the path of a YAML "
                                                 "diagram or a mapping"):
        cosim.load(42)
    with pytest.raises(cosim.DiagramError, match="no such file"):
        cosim.load("no/such/diagram.yaml")


@pytest.mark.parametrize("key, value, words", [
    ("t_end", -1.0, "'t_end' must be greater than t_start"),
    ("t_end", math.inf, "'t_end' must be a finite number"),
    ("step", 0.3, "'step' 0.3 s does not divide"),
    ("step", 1.0, "longer than the run"),
    ("step", math.nan, "'step' must be a finite number"),
    ("record_every", 0, "'record_every' must be >= 1"),
    ("max_result_bytes", 100.0, "the results would take 12 kB"),
])
def test_settings_changed_in_code_are_checked_at_every_run(key, value, words):
    diagram = cosim.load(SMALL)
    assert cosim.run(diagram).status == "ok"
    setattr(diagram.settings, key, value)
    with pytest.raises(cosim.CosimError) as raised:
        cosim.run(diagram)
    assert words in str(raised.value)


@pytest.mark.parametrize("coupling", ["continuous", "jacobi", "gauss-seidel"])
@pytest.mark.parametrize("error", ["RuntimeError", "KeyError", "AttributeError",
                                   "ZeroDivisionError"])
def test_a_block_raising_midway_is_status_failed_with_block_time_and_type(error, coupling):
    diagram = chain(error)
    diagram.settings.coupling = coupling
    results = cosim.run(diagram)
    summary = results.summary
    assert summary["status"] == "failed" and summary["engine"] == "interpreted"
    assert summary["block"] == "bad" and summary["failed_at"] == pytest.approx(0.25)
    assert f"block 'bad', t = 0.25 s: {error}: " in summary["message"]
    assert "broken at t = 0.25" in summary["message"]
    assert len(results.time) == 250 and results.time[-1] == pytest.approx(0.249)
    assert np.all(np.isfinite(results["lag.y"]))


def test_a_block_raising_in_the_monolithic_solve_is_status_failed():
    diagram = chain("RuntimeError")
    diagram.settings.solver = "monolithic"
    summary = cosim.run(diagram).summary
    assert summary["status"] == "failed" and summary["block"] == "bad"
    assert "RuntimeError: broken at t = " in summary["message"]


@pytest.mark.parametrize("coupling", ["continuous", "jacobi"])
def test_ctrl_c_inside_a_block_is_status_interrupted_with_the_results_so_far(coupling):
    diagram = chain("KeyboardInterrupt", at=0.3)
    diagram.settings.coupling = coupling
    results = cosim.run(diagram)
    assert results.summary["status"] == "interrupted"
    assert results.summary["signal"] == "SIGINT"
    assert results.summary["failed_at"] == pytest.approx(0.3)
    assert len(results.time) == 300 and results.summary["t_end"] == pytest.approx(0.299)


class Interrupt:
    """A progress callback that raises KeyboardInterrupt (or SIGTERM's Terminated) once the
    run is past ``fraction``: Ctrl-C arriving in the middle of the loop, deterministically."""

    def __init__(self, fraction: float, kind: type = KeyboardInterrupt):
        self.fraction, self.kind = fraction, kind

    def __call__(self, done: float) -> None:
        if self.fraction <= done < 1.0:
            raise self.kind()


@pytest.mark.parametrize("coupling", ["continuous", "jacobi"])
@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_an_interrupt_in_the_loop_keeps_every_point_computed(engine, coupling):
    from cosim.core.errors import Terminated
    diagram = cosim.load(SMALL)
    diagram.settings.engine, diagram.settings.coupling = engine, coupling
    full = cosim.run(diagram)
    for kind, name in ((KeyboardInterrupt, "SIGINT"), (Terminated, "SIGTERM")):
        stopped = cosim.run(diagram, progress=Interrupt(0.5, kind))
        summary = stopped.summary
        assert summary["status"] == "interrupted" and summary["signal"] == name
        assert 0.2 < summary["t_end"] < 0.5 and summary["message"].endswith(f"by {name}")
        n = len(stopped.time)
        assert summary["steps"] == n - 1
        np.testing.assert_array_equal(stopped.time, full.time[:n])
        np.testing.assert_array_equal(stopped["lag.y"], full["lag.y"][:n])


@pytest.mark.parametrize("coupling", ["continuous", "jacobi"])
@pytest.mark.parametrize("engine", ["generated", "interpreted", "monolithic",
                                    pytest.param("compiled", marks=pytest.mark.needs_cc)])
def test_record_every_keeps_every_nth_point_of_the_full_run(engine, coupling):
    diagram = cosim.load(SMALL)
    diagram.settings.coupling = coupling
    if engine == "monolithic":
        diagram.settings.solver = "monolithic"
    else:
        diagram.settings.engine = engine
    full = cosim.run(diagram)
    diagram.settings.record_every = 7
    thinned = cosim.run(diagram)
    keep = list(range(0, 501, 7)) + [500]
    np.testing.assert_array_equal(thinned.time, full.time[keep])
    np.testing.assert_array_equal(thinned["lag.y"], full["lag.y"][keep])
    assert thinned.summary["record_every"] == 7 and thinned.summary["steps"] == 500


def test_block_names_that_signals_cannot_name_are_refused_in_code():
    with pytest.raises(cosim.DiagramError, match="block name 'plant.x'"):
        cosim.Diagram().add(blocks.Constant("plant.x", value=[1.0]))


def test_infinite_parameters_are_refused_in_code():
    with pytest.raises(cosim.ParameterError, match="'cutoff' must be a finite number, got inf"):
        blocks.TransferFunction("lag", cutoff=math.inf)


def test_every_public_error_type_is_a_cosim_error():
    for name in cosim.__all__:
        value = getattr(cosim, name)
        if isinstance(value, type) and issubclass(value, BaseException):
            assert issubclass(value, cosim.CosimError), name


def test_the_error_estimate_of_a_thinned_run_compares_the_same_points(figure2_yaml):
    settings = {"simulation.t_end": 2.0, "simulation.error_estimate": "halving"}
    full = cosim.run(figure2_yaml, settings).summary["error_estimate"]
    thinned = cosim.run(figure2_yaml, {**settings, "simulation.record_every": 6}
                        ).summary["error_estimate"]
    assert full["reliable"] and thinned["reliable"]
    assert thinned["compared_until"] == pytest.approx(2.0)
    # the largest error over every 6th point (and t_end, 2000 = 6 x 333 + 2): at most the largest over every point
    assert 0 < thinned["max_abs_error"] <= full["max_abs_error"]


def test_no_error_estimate_run_after_an_interrupt():
    diagram = cosim.load({**SMALL, "simulation": {**SMALL["simulation"],
                                                  "error_estimate": "halving"}})
    summary = cosim.run(diagram, progress=Interrupt(0.5)).summary
    assert summary["status"] == "interrupted" and "error_estimate" not in summary


def test_write_outputs_into_a_file_is_an_output_error(tmp_path):
    diagram = cosim.load(SMALL)
    results = cosim.run(diagram)
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    with pytest.raises(cosim.OutputError, match="exists and is not a folder"):
        cosim.write_outputs(results, diagram, a_file)
    written = cosim.write_outputs(results, diagram, tmp_path / "out")
    assert [p.name for p in written] == ["results.csv.gz", "results.csv.gz-metadata.json",
                                         "summary.json"]


def test_the_step_controlled_master_thins_and_stops_as_the_others():
    controlled = {**SMALL, "simulation": {**SMALL["simulation"],
                                          "step_control": {"tolerance": 1e-6}}}
    full = cosim.run(cosim.load(controlled))
    thinned = cosim.run(cosim.load(controlled, {"simulation.record_every": 7}))
    keep = list(range(0, 501, 7)) + [500]
    np.testing.assert_array_equal(thinned.time, full.time[keep])
    np.testing.assert_array_equal(thinned["lag.y"], full["lag.y"][keep])
    diagram = chain("KeyboardInterrupt", at=0.3)
    diagram.settings = cosim.load(controlled).settings
    summary = cosim.run(diagram).summary
    assert summary["status"] == "interrupted" and summary["signal"] == "SIGINT"
    assert 0.29 <= summary["t_end"] < 0.3
