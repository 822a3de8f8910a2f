"""cosim sweep on a local Dask cluster of 2 workers: tables against single runs, diverging and
failing cases, interrupted and resumed sweeps, case lists, plots, and bad arguments."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import psutil
import pytest

import cosim
from cosim.core.errors import SweepError
from cosim.sweep.cases import SweepPlan, parse_grid, parse_pair, split_top_level
from cosim.sweep.plots import heat_grid, metric_values
from cosim.sweep.runner import SweepProgress, dask_client, run_case, run_sweep
from cosim.sweep.table import read_table

# 0.5 s of Figure 2 per case keeps the suite quick; the 5 s metric window is moved into it
SHORT = ["--set", "simulation.t_end=0.5", "--set", "metrics.max_abs_error_after_5s.from=0.2"]
SHORT_OVERRIDES = {"simulation.t_end": 0.5, "metrics.max_abs_error_after_5s.from": 0.2}


def _worker_processes() -> set:
    """Running child processes, less multiprocessing's resource tracker (it lives as long
    as this process does) and children that have already exited (not yet reaped)."""
    running = set()
    for child in psutil.Process().children(recursive=True):
        try:
            if child.status() != psutil.STATUS_ZOMBIE and \
                    not any("resource_tracker" in part for part in child.cmdline()):
                running.add(child)
        except psutil.Error:                 # exited meanwhile
            pass
    return running


@pytest.fixture(scope="module")
def scheduler():
    """One LocalCluster of 2 single-threaded worker processes for the module's sweeps."""
    with dask_client(workers=2) as client:
        yield client.scheduler.address
    assert _worker_processes() == set(), "worker processes left behind"


def _rows(folder):
    columns, rows = read_table(folder / "results.csv")
    return columns, {int(r["case"]): r for r in rows}


def test_grid_sweep_table_matches_single_runs(figure2_yaml, cli, tmp_path, scheduler):
    out = tmp_path / "sweep"
    code, stdout, _ = cli("sweep", figure2_yaml, "--grid", "vsc.phi=0.1,10",
                          "--grid", "actuator.cutoff=50,100", *SHORT, "--out", out,
                          "--scheduler", scheduler)
    assert code == 0
    assert stdout.startswith("4 cases: 4 ok, 0 diverged, 0 failed")
    columns, rows = _rows(out)
    assert columns[:8] == ["case", "status", "at_s", "message", "wall_s", "worker",
                           "vsc.phi", "actuator.cutoff"]
    expected_cases = [(0.1, 50), (0.1, 100), (10, 50), (10, 100)]   # first --grid slowest
    assert sorted(rows) == [0, 1, 2, 3]
    for case, (phi, cutoff) in enumerate(expected_cases):
        row = rows[case]
        assert (float(row["vsc.phi"]), float(row["actuator.cutoff"])) == (phi, cutoff)
        single = cosim.run(cosim.load(figure2_yaml, {**SHORT_OVERRIDES, "vsc.phi": phi,
                                                "actuator.cutoff": cutoff}))
        assert row["status"] == single.summary["status"] == "ok"
        for name, values in single.summary["metrics"].items():
            for i, value in enumerate(values):
                # same code, same floats, written with repr: the table is exact
                assert float(row[f"{name}[{i}]"]) == value, (case, name, i)
    # the cases really differ, so the comparison above can fail
    assert rows[0]["rms_error[1]"] != rows[2]["rms_error[1]"]


def test_diverging_and_failing_cases_do_not_stop_the_sweep(figure2_yaml, cli, tmp_path, scheduler):
    out = tmp_path / "sweep"
    code, _, err = cli("sweep", figure2_yaml, "--grid", "simulation.step=0.001,0.05",
                       "--grid", "plant.m1=1,-1", *SHORT, "--out", out,
                       "--scheduler", scheduler)     # a value the loader refuses: exit 2
    assert code == 2 and "--grid plant.m1=-1: " in err and "must be > 0, got -1" in err
    assert not out.exists()
    code, stdout, _ = cli("sweep", figure2_yaml, "--grid", "simulation.step=0.001,0.05,0.2",
                          "--grid", "simulation.t_end=0.5,0.6",
                          "--set", "metrics.max_abs_error_after_5s.from=0.2", "--out", out,
                          "--scheduler", scheduler)
    assert code == 0
    assert stdout.startswith("6 cases: 2 ok, 3 diverged, 1 failed"), stdout
    _, rows = _rows(out)
    assert rows[0]["status"] == "ok" and float(rows[0]["rms_error[0]"]) > 0
    failed = rows[4]         # each value loads alone; 0.2 s does not divide 0.5 s
    assert failed["simulation.step"] == "0.2" and failed["simulation.t_end"] == "0.5"
    assert failed["status"] == "failed" and "0.5" in failed["message"]
    assert failed["at_s"] == "" and failed["rms_error[0]"] == ""
    diverged = rows[2]       # a 50 ms communication step makes the loop unstable
    single = cosim.run(cosim.load(figure2_yaml, {**SHORT_OVERRIDES, "simulation.step": 0.05}))
    assert single.summary["status"] == diverged["status"] == "diverged"
    assert float(diverged["at_s"]) == single.summary["failed_at"] > 0
    assert diverged["message"] == single.summary["message"]
    assert "divergence bound" in diverged["message"]
    assert diverged["rms_error[0]"] == ""        # metrics of an unfinished run are left empty


def _same_metrics_as_figure2(figure2: Path, rows: dict, phis: list[float],
                             **overrides) -> None:
    """Each row's metrics against a single native run of ``figure2`` with that phi.

    rel 1e-12: the FMU and the compiled loop are generated C doing the same operations as
    the Python loop (measured here: identical); the margin is for a C compiler that
    contracts a*b+c into one fused multiply-add."""
    for case, phi in enumerate(phis):
        assert rows[case]["status"] == "ok", rows[case]["message"]
        single = cosim.run(cosim.load(figure2, {**SHORT_OVERRIDES, "vsc.phi": phi,
                                                **overrides}))
        for name, values in single.summary["metrics"].items():
            for i, value in enumerate(values):
                assert float(rows[case][f"{name}[{i}]"]) == pytest.approx(value, rel=1e-12)


@pytest.mark.needs_cc                # builds fmus/actuator.fmu if missing
def test_sweep_with_an_fmu_block_loads_it_in_each_worker(diagrams_dir, fmus_dir, figure2_yaml, cli,
                                                         tmp_path, scheduler):
    diagram = diagrams_dir / "figure2-fmu-actuator.yaml"
    from tests.system.test_fmu_swap_in import ensure_fmu
    ensure_fmu(fmus_dir, "actuator")      # built here if no test before this one built it
    out = tmp_path / "sweep"
    # Jacobi: the native actuator's inputs are held over each step as the FMU's are, so
    # the two are the same computation (the FMU is the actuator's own generated C)
    code, stdout, _ = cli("sweep", diagram, "--grid", "vsc.phi=0.1,1,10", *SHORT,
                          "--set", "simulation.coupling=jacobi",
                          "--out", out, "--scheduler", scheduler)
    assert code == 0 and stdout.startswith("3 cases: 3 ok"), stdout
    _, rows = _rows(out)
    _same_metrics_as_figure2(figure2_yaml, rows, [0.1, 1, 10],
                             **{"simulation.coupling": "jacobi"})


@pytest.mark.needs_cc
def test_sweep_in_compiled_mode(figure2_yaml, cli, tmp_path, scheduler):
    out = tmp_path / "sweep"
    code, stdout, _ = cli("sweep", figure2_yaml, "--grid", "vsc.phi=0.1,10", *SHORT,
                          "--set", "simulation.engine=compiled", "--out", out,
                          "--scheduler", scheduler)
    _, rows = _rows(out)
    assert code == 0 and stdout.startswith("2 cases: 2 ok"), rows[0]["message"]
    _same_metrics_as_figure2(figure2_yaml, rows, [0.1, 10])


def test_a_case_that_raises_is_a_failed_row(figure2_yaml):
    row = run_case(str(figure2_yaml), {"simulation.t_end": 0.1}, 7, {"vsc.phi": "not a number"})
    assert row["case"] == 7 and row["status"] == "failed" and row["vsc.phi"] == "not a number"
    assert "parameter 'phi'" in row["message"] and row["wall_s"] >= 0


class _InterruptAfter(SweepProgress):
    """Progress that raises KeyboardInterrupt (as Ctrl-C would) after ``cases`` rows."""

    def __init__(self, total: int, cases: int):
        super().__init__(total)
        self.cases = cases

    def update(self, status: str) -> None:
        super().update(status)
        if self.done >= self.cases:
            raise KeyboardInterrupt


def test_interrupted_sweep_keeps_rows_and_resume_runs_only_the_missing(figure2_yaml, cli, tmp_path,
                                                                       scheduler):
    out = tmp_path / "sweep"
    plan = SweepPlan(grid=[("vsc.phi", [0.1, 0.5, 1, 5, 10]), ("actuator.cutoff", [50, 100])])
    with pytest.raises(KeyboardInterrupt):
        run_sweep(figure2_yaml, plan, out, SHORT_OVERRIDES, scheduler=scheduler,
                  progress=_InterruptAfter(10, 3))
    _, kept = _rows(out)
    assert 3 <= len(kept) < 10
    args = ["sweep", figure2_yaml, "--grid", "vsc.phi=0.1,0.5,1,5,10",
            "--grid", "actuator.cutoff=50,100", *SHORT, "--out", out, "--scheduler", scheduler]
    code, _, err = cli(*args)                      # without --resume the folder is kept
    assert code == 2 and "--resume" in err
    code, stdout, _ = cli(*args, "--resume")
    assert code == 0
    assert stdout.startswith(f"10 cases ({len(kept)} from an earlier run): 10 ok")
    _, rows = _rows(out)
    assert sorted(rows) == list(range(10))
    for case, row in kept.items():                 # earlier rows kept, not run again
        assert rows[case] == row
    with open(out / "results.csv") as f:
        assert len(f.readlines()) == 11            # header + each case exactly once


def test_resume_of_a_different_sweep_is_refused(figure2_yaml, cli, tmp_path, scheduler):
    out = tmp_path / "sweep"
    code, _, _ = cli("sweep", figure2_yaml, "--grid", "vsc.phi=0.1", *SHORT, "--out", out,
                     "--scheduler", scheduler)
    assert code == 0
    code, out_text, err = cli("sweep", figure2_yaml, "--grid", "vsc.phi=0.2", *SHORT, "--out", out,
                              "--resume", "--scheduler", scheduler)
    assert code == 2 and out_text == ""
    assert err.count("\n") == 1 and "holds a different sweep" in err


def test_monte_carlo_sweep_and_plots(figure2_yaml, cli, tmp_path, scheduler):
    out = tmp_path / "mc"
    code, stdout, _ = cli("sweep", figure2_yaml, "--sample", "6", "--uniform", "plant.m1=0.5,1.5",
                          "--uniform", "plant.m2=0.5,1.5", "--seed", "1", *SHORT,
                          "--out", out, "--scheduler", scheduler, "--plot", "rms_error")
    assert code == 0 and "6 cases: 6 ok" in stdout
    _, rows = _rows(out)
    cases = SweepPlan(uniform=[("plant.m1", 0.5, 1.5), ("plant.m2", 0.5, 1.5)], samples=6,
                      seed=1).cases()
    for case, values in enumerate(cases):
        assert float(rows[case]["plant.m1"]) == values["plant.m1"]
        assert float(rows[case]["plant.m2"]) == values["plant.m2"]
    assert (out / "sweep_rms_error.png").stat().st_size > 5_000
    code, stdout, _ = cli("sweep-plot", out, "rms_error[1]", "--x", "plant.m1")
    assert code == 0 and (out / "sweep_rms_error_1.png").stat().st_size > 5_000


def test_heat_map_marks_diverged_and_failed_cells(figure2_yaml, cli, tmp_path, scheduler):
    out = tmp_path / "sweep"
    code, _, _ = cli("sweep", figure2_yaml, "--grid", "simulation.step=0.001,0.05,0.2",
                     "--grid", "simulation.t_end=0.5,0.6",
                     "--set", "metrics.max_abs_error_after_5s.from=0.2", "--out", out,
                     "--scheduler", scheduler)
    assert code == 0
    code, _, _ = cli("sweep-plot", out, "max_abs_error_after_5s")
    assert code == 0 and (out / "sweep_max_abs_error_after_5s.png").stat().st_size > 5_000
    _, rows = read_table(out / "results.csv")
    values = metric_values(rows, "max_abs_error_after_5s")
    xs, ys, grid, marks = heat_grid(rows, values, [r["simulation.step"] for r in rows],
                                    [r["simulation.t_end"] for r in rows])
    assert xs == ["0.001", "0.05", "0.2"] and ys == ["0.5", "0.6"]
    # 0.2 s does not divide 0.5 s: that case fails as the worker loads it (each value
    # loads alone, so the sweep starts); 50 and 200 ms steps diverge
    assert marks == {(0, 1): {"D"}, (0, 2): {"F"}, (1, 1): {"D"}, (1, 2): {"D"}}
    for r, t_end in ((0, 0.5), (1, 0.6)):      # the ok cells hold the worst joint's error
        single = cosim.run(cosim.load(figure2_yaml, {**SHORT_OVERRIDES,
                                                     "simulation.t_end": t_end}))
        assert grid[r, 0] == max(single.summary["metrics"]["max_abs_error_after_5s"])
    assert np.isnan(grid[0, 2]) and np.isnan(grid[0, 1])
    code, _, _ = cli("sweep-plot", out, "rms_error[0]", "--x", "simulation.t_end", "--out",
                     tmp_path / "vs_t_end.png")          # one line per step, marks below
    assert code == 0 and (tmp_path / "vs_t_end.png").stat().st_size > 5_000


def test_local_cluster_is_closed_on_error():
    before = _worker_processes()          # the module's cluster, if it is up
    with pytest.raises(RuntimeError, match="boom"):
        with dask_client(workers=1) as client:
            assert len(client.scheduler_info()["workers"]) == 1
            raise RuntimeError("boom")
    assert _worker_processes() <= before


# -- case lists ---------------------------------------------------------------------------

def test_cases_are_the_same_for_the_same_arguments():
    def plan(seed):
        return SweepPlan(grid=[("vsc.phi", [0.1, 1])], uniform=[("plant.m1", 0.5, 1.5)],
                         normal=[("plant.m2", 1.0, 0.1)], samples=3, seed=seed)
    cases = plan(1).cases()
    assert cases == plan(1).cases() and cases != plan(2).cases()
    assert len(cases) == 6 and [c["vsc.phi"] for c in cases] == [0.1] * 3 + [1] * 3
    assert cases[0]["plant.m1"] == cases[3]["plant.m1"]       # same samples per grid point
    assert all(0.5 <= c["plant.m1"] < 1.5 for c in cases)


def test_grid_values_are_read_like_set():
    assert parse_grid("vsc.phi=0.1,[1, 2],10") == ("vsc.phi", [0.1, [1, 2], 10])
    assert parse_grid("vsc.mode=sat,sgn") == ("vsc.mode", ["sat", "sgn"])
    assert split_top_level("a,{b: 1, c: 2}") == ["a", "{b: 1, c: 2}"]
    assert parse_pair("plant.m1=0.5, 1.5", "--uniform") == ("plant.m1", 0.5, 1.5)
    with pytest.raises(SweepError, match="two numbers"):
        parse_pair("plant.m1=0.5", "--uniform")


# -- bad arguments: exit 2, one line, before any cluster starts ---------------------------

@pytest.mark.parametrize("args, message", [
    (["--grid", "vsc.phi"], "--grid expects PATH=..."),
    (["--grid", "vsc.phi=0.1,,1"], "empty value"),
    (["--grid", "nosuch.phi=1,2"], "no block 'nosuch'"),
    (["--grid", "vsc.nosuch=1,2"], "block 'vsc' (vsc) has no parameter 'nosuch'"),
    (["--grid", "simulation.nosuch=1"], "no setting 'nosuch'"),
    (["--grid", "vsc.phi=1", "--grid", "vsc.phi=2"], "'vsc.phi' is swept twice"),
    (["--grid", "vsc.phi=1", "--set", "vsc.phi=2"], "'vsc.phi' is both swept and --set"),
    (["--grid", "vsc.phi=1", "--set", "plant.m1=-1"], "parameter 'm1' must be > 0"),
    (["--sample", "3", "--uniform", "plant.m1=1.5,0.5"], "lo must be < hi"),
    (["--sample", "3", "--normal", "plant.m1=1,0"], "sd must be > 0"),
    (["--uniform", "plant.m1=0.5,1.5"], "need --sample N"),
    (["--sample", "3"], "needs at least one --uniform"),
    (["--sample", "0", "--uniform", "plant.m1=0.5,1.5"], "--sample must be >= 1"),
    ([], "nothing to sweep"),
    (["--grid", "vsc.phi=1", "--workers", "0"], "--workers must be >= 1"),
    (["--grid", "vsc.phi=1", "--timeout", "0"], "--timeout must be > 0"),
    (["--grid", "vsc.phi=1", "--workers", "2", "--scheduler", "tcp://x:1"], "not allowed"),
    (["--grid", "vsc.phi=1", "--plot", "nosuch"], "no metric 'nosuch'"),
])
def test_bad_arguments_give_one_line_and_exit_2(figure2_yaml, cli, tmp_path, args, message):
    code, out, err = cli("sweep", figure2_yaml, *args, "--out", tmp_path / "never")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("cosim: error: ") and message in err
    assert not (tmp_path / "never").exists()


def test_a_scheduler_that_does_not_answer_is_one_line_and_writes_nothing(figure2_yaml, cli,
                                                                          tmp_path):
    out = tmp_path / "never"
    code, stdout, err = cli("sweep", figure2_yaml, "--grid", "vsc.phi=1", "--out", out,
                            "--scheduler", "tcp://127.0.0.1:1", "--timeout", "0.5")
    assert code == 2 and stdout == "" and err.count("\n") == 1
    assert "--scheduler tcp://127.0.0.1:1: cannot connect" in err and not out.exists()


def test_sweep_plot_bad_arguments(figure2_yaml, cli, tmp_path, scheduler):
    code, _, err = cli("sweep-plot", tmp_path, "rms_error")
    assert code == 2 and err.count("\n") == 1 and "no sweep here" in err
    out = tmp_path / "sweep"
    assert cli("sweep", figure2_yaml, "--grid", "vsc.phi=0.1,1", *SHORT, "--out", out,
               "--scheduler", scheduler)[0] == 0
    for args, message in ((["nosuch"], "no metric 'nosuch' in the table"),
                          (["rms_error", "--x", "plant.m1"], "'plant.m1' is not swept")):
        code, _, err = cli("sweep-plot", out, *args)
        assert code == 2 and err.count("\n") == 1 and message in err
    assert json.loads((out / "sweep.json").read_text())["cases"] == [{"vsc.phi": 0.1},
                                                                    {"vsc.phi": 1}]


def test_table_drops_a_torn_last_line_on_resume(tmp_path):
    from cosim.sweep.table import FIXED_COLUMNS, SweepTable
    path = tmp_path / "results.csv"
    table = SweepTable(path, FIXED_COLUMNS + ["vsc.phi"])
    table.add({"case": 0, "status": "ok", "message": "", "vsc.phi": 0.1, "rms_error[0]": 0.25})
    table.add({"case": 1, "status": "failed", "message": "bad, \"quoted\"\nline", "vsc.phi": 1})
    with open(path, "a") as f:
        f.write("2,ok,,,0.5")                        # a row cut off mid-write
    resumed = SweepTable.resume(path, FIXED_COLUMNS + ["vsc.phi"])
    assert [r["case"] for r in resumed.rows] == ["0", "1"]
    assert resumed.rows[1]["message"] == "bad, \"quoted\"\nline"
    assert read_table(path)[1] == resumed.rows        # rewritten without the torn line
    assert float(read_table(path)[1][0]["rms_error[0]"]) == 0.25


def test_force_starts_a_sweep_over_an_earlier_one_resume_needs_the_same(tmp_path):
    """The folder rules of a sweep, checked before any cluster: an earlier sweep is refused
    without --resume or --force, a different one refused by --resume."""
    from cosim.core.errors import SweepError
    from cosim.sweep.runner import PLAN_NAME, TABLE_NAME, _check_folder

    out = tmp_path / "s"
    out.mkdir()
    record = {"diagram": "d.yaml", "set": {}, "plan": {}, "cases": [{"a.k": 1}]}
    (out / PLAN_NAME).write_text(json.dumps(record))
    (out / TABLE_NAME).write_text("case,status\n")
    with pytest.raises(SweepError, match="already holds a sweep; add --resume to finish it, "
                                         "--force to replace it"):
        _check_folder(out, record, resume=False)
    assert _check_folder(out, record, resume=False, force=True) is False   # a new sweep
    assert _check_folder(out, record, resume=True) is True                 # the same one
    with pytest.raises(SweepError, match="holds a different sweep"):
        _check_folder(out, {**record, "cases": []}, resume=True)
