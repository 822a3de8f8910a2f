"""What cosim run says when a run did not end ok: when it stopped, what was saved."""
from __future__ import annotations

from pathlib import Path

from cosim.cli.run import describe, exit_status

SUMMARY = {"status": "interrupted", "t_end": 0.46, "steps": 460, "step": 0.001,
           "solver": "cosim", "engine": "generated", "wall_time_s": 1.5,
           "coupling": "continuous", "metrics": {}, "signal": "SIGINT", "failed_at": 0.475}


def test_an_interrupted_run_says_when_and_what_was_saved(capsys):
    text = describe(SUMMARY, Path("runs/x"), ["results.csv", "summary.json", "tracking.png"])
    assert text.startswith("interrupted at t = 0.475 s (results up to t = 0.46 s)")
    assert "no error estimate (the run was interrupted before its end)" in text
    assert text.endswith("saved in runs/x/: results.csv, summary.json, tracking.png")
    assert exit_status(SUMMARY, Path("runs/x")) == 130
    assert capsys.readouterr().err.strip() == (
        "cosim: interrupted by SIGINT at t = 0.475 s; the results up to t = 0.46 s are "
        "saved in runs/x/")


def test_interrupted_during_the_error_estimate_has_no_failure_time(capsys):
    summary = {**SUMMARY, "failed_at": None, "t_end": 20.0, "signal": "SIGTERM"}
    assert describe(summary, Path("o"), ["results.csv"]).startswith(
        "interrupted at t = 20 s (results up to t = 20 s)")
    assert exit_status(summary, Path("o")) == 143
    assert "interrupted by SIGTERM; the results up to t = 20 s" in capsys.readouterr().err
