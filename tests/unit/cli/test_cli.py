"""The cosim command as a user runs it: outputs, overrides, validate, the block list."""
from __future__ import annotations

import csv
import gzip
import json

import numpy as np
import pytest


@pytest.fixture(scope="module")
def figure2_run(figure2_yaml, tmp_path_factory):
    from cosim.cli.main import main
    out = tmp_path_factory.mktemp("figure2")
    code = main(["run", str(figure2_yaml), "--out", str(out), "--set", "simulation.t_end=2",
                 "--plots"])
    return code, out


def test_run_writes_results_summary_and_plots(figure2_run):
    code, out = figure2_run
    assert code == 0
    with gzip.open(out / "results.csv.gz", "rt") as f:     # the default format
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
    # results.csv.gz has 6 significant digits by default (--precision)
    assert summary["csv_precision"] == 6 and summary["results_format"] == "csv.gz"
    assert metrics["final_p_hat"] == pytest.approx(final, rel=5e-6)
    assert metrics["final_p_hat"] != pytest.approx(final, rel=1e-12)
    for plot in ("tracking.png", "estimates.png"):               # asked for with --plots
        assert (out / plot).stat().st_size > 10_000


def test_run_writes_no_plots_unless_asked_and_no_matplotlib(figure2_yaml, tmp_path):
    import subprocess
    import sys
    probe = ("import sys; from cosim.cli.main import main; code = main(sys.argv[1:]); "
             "assert 'matplotlib' not in sys.modules, 'matplotlib imported'; sys.exit(code)")
    done = subprocess.run([sys.executable, "-c", probe, "run", str(figure2_yaml), "--out",
                           str(tmp_path / "out"), "--set", "simulation.t_end=0.2", "-q"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        ".cosim-files", ".cosim.lock", "results.csv.gz", "results.csv.gz-metadata.json",
        "run.log", "summary.json"]


def test_run_precision_exact_reads_back_the_runs_numbers_bit_for_bit(figure2_yaml, tmp_path):
    import cosim
    from cosim.cli.main import main
    from cosim.output.results import Results
    overrides = {"simulation.t_end": 0.5, "simulation.error_estimate": "none"}
    args = [f"--set={key}={value}" for key, value in overrides.items()]
    assert main(["run", str(figure2_yaml), "--out", str(tmp_path / "x"), "--precision",
                 "exact", "-q", *args]) == 0
    assert main(["run", str(figure2_yaml), "--out", str(tmp_path / "six"), "-q", *args]) == 0
    run = cosim.run(cosim.load(figure2_yaml, overrides))
    exact, six = Results.read(tmp_path / "x"), Results.read(tmp_path / "six")
    assert np.array_equal(exact.time, run.time)
    for name in run.signals:
        assert np.array_equal(exact[name], run[name]), name        # every bit
        assert np.allclose(six[name], run[name], rtol=5e-6, atol=0)
    assert exact.summary["csv_precision"] == 17 and six.summary["csv_precision"] == 6
    # and what Results.read gives is exactly what the file holds
    text = gzip.open(tmp_path / "six" / "results.csv.gz", "rt").read().splitlines()[-1].split(",")
    assert [float(v) for v in text] == [six.time[-1], *np.concatenate(
        [six[name][-1] for name in six.signals])]


@pytest.mark.parametrize("value", ["0", "18", "six"])
def test_run_precision_out_of_range_is_one_line(figure2_yaml, cli, tmp_path, value):
    code, _, err = cli("run", figure2_yaml, "--out", tmp_path / "p", "--precision", value)
    assert code == 2 and err.count("\n") == 1 and "significant digits" in err
    assert not (tmp_path / "p").exists()


def test_the_cli_precision_constants_are_the_writers(figure2_yaml):
    from cosim.cli import run
    from cosim.output.results import EXACT_PRECISION
    from cosim.output.writer import RUN_PRECISION
    assert (run.RUN_PRECISION, run.EXACT_PRECISION) == (RUN_PRECISION, EXACT_PRECISION)


def test_set_overrides_a_block_parameter(figure2_yaml, cli, tmp_path):
    code, out, _ = cli("run", figure2_yaml, "--out", tmp_path, "--set", "simulation.t_end=0.5",
                       "--set", "estimator.p0=[1.0, 1.0]")
    assert code == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["steps"] == 500
    with gzip.open(tmp_path / "results.csv.gz", "rt") as f:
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
