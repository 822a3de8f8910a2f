"""The cosim command as a user runs it: outputs, overrides, validate, the block list."""
from __future__ import annotations

import csv
import json

import pytest


@pytest.fixture(scope="module")
def figure2_run(figure2_yaml, tmp_path_factory):
    from cosim.cli.main import main
    out = tmp_path_factory.mktemp("figure2")
    code = main(["run", str(figure2_yaml), "--out", str(out), "--set", "simulation.t_end=2"])
    return code, out


def test_run_writes_results_summary_and_plots(figure2_run):
    code, out = figure2_run
    assert code == 0
    with open(out / "results.csv") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = list(reader)
    assert header[0] == "time"
    for column in ("plant.q[0]", "plant.q[1]", "estimator.p_hat[1]", "reference.qbar[0]"):
        assert column in header
    assert len(rows) == 2001 and float(rows[-1][0]) == pytest.approx(2.0)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["steps"] == 2000
    assert summary["t_end"] == pytest.approx(2.0) and summary["wall_time_s"] > 0
    metrics = summary["metrics"]
    assert set(metrics) == {"max_abs_error_after_5s", "rms_error", "final_p_hat"}
    assert metrics["max_abs_error_after_5s"] is None          # the run ended before 5 s
    assert len(metrics["rms_error"]) == 2 and len(metrics["final_p_hat"]) == 2
    final = [float(rows[-1][header.index(f"estimator.p_hat[{i}]")]) for i in range(2)]
    assert metrics["final_p_hat"] == pytest.approx(final, rel=1e-9)
    for plot in ("tracking.png", "estimates.png"):
        assert (out / plot).stat().st_size > 10_000


def test_set_overrides_a_block_parameter(figure2_yaml, cli, tmp_path):
    code, out, _ = cli("run", figure2_yaml, "--out", tmp_path, "--set", "simulation.t_end=0.5",
                       "--set", "estimator.p0=[1.0, 1.0]")
    assert code == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["steps"] == 500
    with open(tmp_path / "results.csv") as f:
        header, first = next(csv.reader(f)), next(csv.reader(f))
    assert float(first[header.index("estimator.p_hat[0]")]) == 1.0


def test_summary_is_printed(figure2_yaml, cli, tmp_path):
    code, out, _ = cli("run", figure2_yaml, "--out", tmp_path, "--set", "simulation.t_end=0.2")
    assert code == 0
    assert out.startswith("ok: t_end = 0.2 s, 200 steps") and "rms_error" in out


def test_validate_prints_the_evaluation_order(figure2_yaml, cli):
    code, out, _ = cli("validate", figure2_yaml)
    assert code == 0
    assert "10 blocks" in out and "8 states" in out and "plant -> reference" in out


def test_block_list_names_every_library_block(cli):
    import blocks
    code, out, _ = cli("blocks")
    assert code == 0
    for name in blocks.LIBRARY:
        assert f"{name} (" in out


def test_progress_bar_appears_only_on_long_runs():
    import io

    from cosim.output.progress import ProgressBar
    stream = io.StringIO()
    bar = ProgressBar("running", delay=3600, stream=stream)
    bar(0.5), bar(1.0)
    assert stream.getvalue() == ""
    bar = ProgressBar("running", delay=0.0, stream=stream)
    bar(0.5), bar(1.0)
    assert "50.0%" in stream.getvalue() and stream.getvalue().endswith("\n")
