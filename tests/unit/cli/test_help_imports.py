"""``cosim --help`` stays light (issue 26: <= 0.3 s): building every subcommand's parser
imports none of the numeric libraries, nor logging, dataclasses or json (each ~30 ms of a
fresh process; they are imported when a command runs). Checked in a fresh process by what
it has in ``sys.modules`` after the help, not by timing it."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
#: what the help must not import (each found in sys.modules before this was fixed, but the
#: numeric ones, which were already lazy)
HEAVY = ("numpy", "scipy", "matplotlib", "control", "yaml", "logging", "dataclasses",
         "json", "cosim.core.settings", "cosim.output.folder")

PROBE = f"""
import sys
from cosim.cli.main import main
try:
    main(sys.argv[1:])
except SystemExit:
    pass
print(' '.join(m for m in {HEAVY!r} if m in sys.modules))
"""


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["reproduce", "--help"]])
def test_help_imports_no_heavy_module(argv):
    environment = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True,
                          text=True, cwd=ROOT, env=environment, check=True)
    assert "usage: cosim" in done.stdout
    assert done.stdout.splitlines()[-1] == "", f"--help imported {done.stdout.splitlines()[-1]}"


def test_a_command_still_logs_after_the_help_stayed_light(tmp_path):
    """The console log handler is set up once the arguments are parsed: -v still says
    what is done (the move of the logging set-up out of cosim.cli.common)."""
    environment = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-m", "cosim", "-v", "run",
                           str(ROOT / "diagrams" / "figure2.yaml"), "--set",
                           "simulation.t_end=0.05", "--out", str(tmp_path / "out")],
                          capture_output=True, text=True, cwd=tmp_path, env=environment)
    assert done.returncode == 0, done.stderr
    assert "cosim: INFO: " in done.stderr and "ok at t = 0.05 s" in done.stderr
