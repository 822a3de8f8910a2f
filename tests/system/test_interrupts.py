"""Signals and concurrent runs on the real command, in its own process: SIGINT and SIGTERM
stop the loop, the results so far and a summary with ``status: interrupted`` are written,
exit 130 / 143; two runs into one --out at once: one runs, the other is refused."""
from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

#: long enough to be still running when the signal comes, thinned so it stays small
LONG = ["--set", "simulation.t_end=2000", "--set", "simulation.record_every=20"]


def start(figure2_yaml: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "cosim", "run", str(figure2_yaml),
                             "--out", str(out), *LONG, *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # (a suite started in the background of a shell has SIGINT ignored: the child would
    # inherit that, and Python keeps ignoring Ctrl-C)


def wait_for_the_loop(process: subprocess.Popen, out: Path, after_s: float) -> None:
    """Until the run holds its folder (the loop starts right after), then ``after_s``."""
    deadline = time.monotonic() + 60
    while not (out / ".cosim.lock").exists():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(after_s)


def read_times(out: Path) -> list[float]:
    with open(out / "results.csv") as f:
        return [float(row[0]) for row in list(csv.reader(f))[1:]]


@pytest.mark.parametrize("engine, after_s", [("generated", 1.5), ("interpreted", 2.0)])
@pytest.mark.parametrize("sent, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_run_and_the_results_so_far_are_written(figure2_yaml, tmp_path,
                                                                   engine, after_s, sent,
                                                                   status):
    out = tmp_path / "out"
    process = start(figure2_yaml, out, "--engine", engine, "--plots")
    wait_for_the_loop(process, out, after_s)
    process.send_signal(sent)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == status, stderr
    name = signal.Signals(sent).name
    assert stderr.strip().endswith(f"interrupted by {name}") and "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["signal"] == name
    times = read_times(out)
    assert 0 < times[-1] < 2000 and times[-1] == pytest.approx(summary["t_end"])
    assert len(times) == summary["steps"] // 20 + 1        # every 20th point, none lost
    assert (out / "tracking.png").exists()
    assert not [p for p in out.iterdir() if p.name.startswith(".tmp-")]


def test_two_runs_into_one_folder_at_once_one_runs_one_is_refused(figure2_yaml, tmp_path):
    out = tmp_path / "shared"
    first = start(figure2_yaml, out, "--set", "simulation.t_end=400")    # about 3 s
    wait_for_the_loop(first, out, 0.0)
    second = start(figure2_yaml, out, "--set", "simulation.t_end=20")
    _, refused = second.communicate(timeout=120)
    _, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    assert second.returncode == 2
    assert "another cosim run is writing into this folder" in refused
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and read_times(out)[-1] == pytest.approx(400.0)
