"""Time events, the event iteration's limit, the results of an event (two rows,
events.csv, record_every) and the command line, on the hybrid master."""
from __future__ import annotations

import numpy as np
import pytest

import blocks
import cosim
from cosim.cli.main import main
from cosim.output.results import Results
from cosim.output.writer import write_outputs
from tests.hybrid_blocks import BouncingBall, Integrator, Step, Toggle, diagram


def test_a_step_off_the_grid_is_seen_at_its_time_exactly():
    results = cosim.run(diagram(Step("s", at=0.2503), Integrator("i"),
                                connections=[("s.y", "i.u")], t_end=1.0))
    assert results.events == [(0.2503, "s", "time", "next_time_event")]
    assert abs(results["i.y[0]"][-1] - (1.0 - 0.2503)) < 1e-12
    grid = np.round(results.time, 9) == results.time
    expected = np.maximum(results.time[grid] - 0.2503, 0.0)
    assert np.max(np.abs(results["i.y[0]"][grid] - expected)) < 1e-12
    rows = np.where(results.time == 0.2503)[0]
    assert list(results["s.y[0]"][rows]) == [0.0, 1.0]


def test_an_event_iteration_that_never_settles_names_the_block():
    results = cosim.run(diagram(Toggle("toggle"), t_end=0.1, max_event_iterations=7))
    summary = results.summary
    assert summary["status"] == "failed" and summary["block"] == "toggle"
    assert "max_event_iterations = 7" in summary["message"]
    assert summary["failed_at"] == pytest.approx(0.0503, abs=1e-12)
    assert len(results.events) == 7 and results.time[-1] == pytest.approx(0.0503)


def test_record_every_keeps_the_event_rows_and_events_csv_lists_them(tmp_path):
    d = diagram(BouncingBall("ball"), t_end=4.0, record_every=100)
    results = cosim.run(d)
    assert len(results.events) == 2
    assert len(results.time) == 41 + 4
    write_outputs(results, d, tmp_path)
    lines = (tmp_path / "events.csv").read_text().splitlines()
    assert lines[0] == "time,block,kind,function" and len(lines) == 3
    assert lines[1].endswith(",ball,zero_crossing,impact")
    back = Results.read(tmp_path)
    assert [e[0] for e in back.events] == [e[0] for e in results.events]
    assert len(back.time) == len(results.time)


def test_a_diagram_without_hybrid_blocks_writes_no_events_csv(tmp_path):
    d = diagram(Integrator("i"), Integrator("j"), connections=[("j.y", "i.u"), ("i.y", "j.u")],
                t_end=0.01)
    results = cosim.run(d)
    write_outputs(results, d, tmp_path)
    assert not (tmp_path / "events.csv").exists() and "events" not in results.summary


YAML = """\
simulation: {{t_end: 5.0, step: 0.001, error_estimate: none{extra}}}
blocks:
  ball: {{type: test_bouncing_ball, stop_at: 1}}
"""


@pytest.fixture
def registered(monkeypatch):
    monkeypatch.setitem(blocks.LIBRARY, "test_bouncing_ball", BouncingBall)


def test_the_command_line_stops_cleanly_with_exit_status_0(registered, tmp_path, capsys):
    path = tmp_path / "ball.yaml"
    path.write_text(YAML.format(extra=""))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    captured = capsys.readouterr()
    assert "stopped" in captured.out and "the ball's impact 1" in captured.err
    assert (tmp_path / "out" / "events.csv").is_file()


@pytest.mark.parametrize("extra, words", [
    (", engine: generated", "engine: generated needs every block's equations"),
    (", engine: compiled", "engine: compiled runs a hybrid diagram in C from every block"),
    (", solver: monolithic, method: adams", "method adams (odeint) has no dense output"),
])
def test_what_cannot_run_hybrid_blocks_refuses_with_exit_status_2(registered, tmp_path,
                                                                   capsys, extra, words):
    path = tmp_path / "ball.yaml"
    path.write_text(YAML.format(extra=extra))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert words in err and "block 'ball'" in err and "Traceback" not in err
    assert err.count("\n") == 1


def test_cosim_plot_marks_the_events_of_a_run_folder(tmp_path, monkeypatch):
    d = diagram(BouncingBall("ball"), t_end=4.0)
    write_outputs(cosim.run(d), d, tmp_path / "run")
    drawn = []
    import cosim.output.viewer as viewer
    real = viewer.mark_events
    monkeypatch.setattr(viewer, "mark_events",
                        lambda axes, results, *a: drawn.append(real(axes, results, *a))
                        or drawn[-1])
    assert main(["plot", str(tmp_path / "run"), "ball.h", "--output",
                 str(tmp_path / "ball.png")]) == 0
    assert drawn == [2] and (tmp_path / "ball.png").stat().st_size > 0


def test_exporting_a_hybrid_block_that_does_not_trace_is_refused_naming_why(registered,
                                                                            tmp_path,
                                                                            capsys):
    path = tmp_path / "ball.yaml"
    path.write_text(YAML.format(extra=""))
    assert main(["export-fmu", str(path), "--block", "ball", "-o",
                 str(tmp_path / "ball.fmu")]) == 2
    err = capsys.readouterr().err
    assert "cannot export: block 'ball' (test_bouncing_ball): its equations change the " \
           "block's own attribute(s) impacts" in err and "Traceback" not in err
    assert not (tmp_path / "ball.fmu").exists()


def test_a_discrete_blocks_sample_time_option_may_be_off_the_grid(registered, tmp_path,
                                                                  monkeypatch):
    from tests.unit.solvers.test_hybrid_engine_choice import NoPeriod
    from tests.hybrid_blocks import FirstOrder
    monkeypatch.setitem(blocks.LIBRARY, "test_no_period", NoPeriod)
    monkeypatch.setitem(blocks.LIBRARY, "test_first_order", FirstOrder)
    path = tmp_path / "pi.yaml"
    path.write_text("simulation: {t_end: 0.01, step: 0.001, error_estimate: none}\n"
                    "blocks:\n  plant: {type: test_first_order}\n"
                    "  pi: {type: test_no_period, sample_time: 0.0003, sample_offset: 0.0001}\n"
                    "connections:\n  - [plant.y, pi.y]\n  - [pi.u, plant.u]\n")
    results = cosim.run(cosim.load(path))
    assert results.summary["status"] == "ok"


@pytest.mark.parametrize("make, t_end", [(lambda: BouncingBall("ball"), 4.0),
                                         (lambda: BouncingBall("ball", stop_at=1), 4.0)])
def test_the_error_estimate_compares_the_grid_rows_and_is_reliable(make, t_end):
    d = diagram(make(), t_end=t_end, error_estimate="halving")
    estimate = cosim.run(d).summary["error_estimate"]
    assert estimate["reliable"] is True, estimate
    assert estimate["max_abs_error"] < 1e-9         # RK4 is exact between impacts
