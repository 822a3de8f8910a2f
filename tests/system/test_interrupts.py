"""Signals and concurrent runs on the real command, in its own process: SIGINT and SIGTERM
stop the loop, the results so far and a summary with ``status: interrupted`` are written,
the message says when and where, exit 130 / 143; two runs into one --out at once: one
runs, the other is refused.

The signal is sent once the run says its loop has advanced (the progress bar it draws on a
terminal, here a pseudo-terminal, shows a fraction above 0), never after a guessed sleep,
so a loaded machine only makes the test slower, not wrong."""
from __future__ import annotations

import csv
import gzip
import json
import os
import pty
import re
import select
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


def wait_for_the_lock(process: subprocess.Popen, out: Path) -> None:
    """Until the run holds its folder (its lock file is there)."""
    deadline = time.monotonic() + 600
    while not (out / ".cosim.lock").exists():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.05)


def read_times(out: Path) -> list[float]:
    with gzip.open(out / "results.csv.gz", "rt") as f:
        return [float(row[0]) for row in list(csv.reader(f))[1:]]


class OnTerminal:
    """``cosim run`` with its stderr on a pseudo-terminal (so it draws its progress bar)."""

    def __init__(self, figure2_yaml: Path, out: Path, *extra: str):
        self.master, slave = pty.openpty()
        self.process = subprocess.Popen(
            [sys.executable, "-m", "cosim", "run", str(figure2_yaml), "--out", str(out), *LONG,
             *extra], stdout=subprocess.PIPE, stderr=slave, text=True,
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        os.close(slave)
        self.seen = ""

    def read(self, timeout_s: float) -> str:
        """What the run wrote on the terminal within ``timeout_s`` ("" at its end)."""
        ready, _, _ = select.select([self.master], [], [], timeout_s)
        if not ready:
            return ""
        try:
            text = os.read(self.master, 4096).decode(errors="replace")
        except OSError:                      # EIO: the run closed the terminal
            return ""
        self.seen += text
        return text

    def wait_until_advanced(self) -> float:
        """Until the progress bar shows the loop past its start; that fraction."""
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline:
            assert self.process.poll() is None, self.seen
            self.read(1.0)
            fractions = [float(f) for f in re.findall(r"\] +([0-9.]+)%", self.seen)]
            if fractions and fractions[-1] > 0:
                return fractions[-1] / 100
        raise AssertionError(f"no progress within 600 s: {self.seen!r}")

    def finish(self) -> str:
        """Wait for the end; the terminal's text after the bar (the messages)."""
        self.process.wait(timeout=600)
        while self.read(0.5):
            pass
        os.close(self.master)
        return self.seen.replace("\r\n", "\n").rsplit("\r", 1)[-1]


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
@pytest.mark.parametrize("sent, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_run_and_the_results_so_far_are_written(figure2_yaml, tmp_path,
                                                                   engine, sent, status):
    out = tmp_path / "out"
    run = OnTerminal(figure2_yaml, out, "--engine", engine, "--plots")
    fraction = run.wait_until_advanced()             # the "started" marker: the loop's own
    run.process.send_signal(sent)
    stderr = run.finish()
    stdout = run.process.stdout.read()
    assert run.process.returncode == status, stderr
    name = signal.Signals(sent).name
    summary = json.loads((out / "summary.json").read_text())
    times = read_times(out)
    assert "Traceback" not in stderr
    message = stderr.strip().splitlines()[-1]
    assert re.fullmatch(rf"cosim: interrupted by {name} at t = [0-9.e+-]+ s; the results up "
                        rf"to t = {summary['t_end']:g} s are saved in {re.escape(str(out))}/",
                        message), message
    assert summary["status"] == "interrupted" and summary["signal"] == name
    assert f"interrupted at t = {summary['failed_at']:.6g} s" in stdout
    assert "saved in" in stdout and "results.csv" in stdout and "summary.json" in stdout
    assert "simulation.error_estimate: none" not in stdout
    assert fraction * 2000 <= summary["failed_at"] < 2000
    assert 0 < times[-1] < 2000 and times[-1] == pytest.approx(summary["t_end"])
    assert len(times) == summary["steps"] // 20 + 1        # every 20th point, none lost
    assert (out / "tracking.png").exists()
    assert not [p for p in out.iterdir() if p.name.startswith(".tmp-")]


def test_two_runs_into_one_folder_at_once_one_runs_one_is_refused(figure2_yaml, tmp_path):
    out = tmp_path / "shared"
    first = start(figure2_yaml, out)                 # 2000 s: running until stopped
    wait_for_the_lock(first, out)
    second = start(figure2_yaml, out, "--set", "simulation.t_end=20")
    _, refused = second.communicate(timeout=600)
    assert first.poll() is None                      # still running: the refusal was its lock
    first.send_signal(signal.SIGTERM)
    _, err = first.communicate(timeout=600)
    assert second.returncode == 2
    assert "another cosim run is writing into this folder" in refused
    assert first.returncode == 143, err
    summary = json.loads((out / "summary.json").read_text())
    # results.csv writes time with 12 significant digits (cosim.output.results), summary.json
    # the float itself (18.240000000000002 against 18.24): the last row is t_end to those
    assert summary["status"] == "interrupted"
    assert read_times(out)[-1] == pytest.approx(summary["t_end"], rel=1e-11, abs=0)
