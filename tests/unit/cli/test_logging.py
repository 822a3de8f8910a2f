"""-v/-q on every command, and run.log in the run folder with what the run logged, the
FMUs' own messages included."""
from __future__ import annotations

import pytest

from cosim.cli.main import COMMAND_MODULES, build_parser
from tests.fmu_helpers import build_fmus, load_written

SHORT = ("--set", "simulation.t_end=0.2")


def test_every_command_takes_verbose_and_quiet():
    parser = build_parser()
    commands = next(a for a in parser._actions if a.dest == "command").choices
    assert len(commands) >= len(COMMAND_MODULES)
    for name, command in commands.items():
        options = {o for a in command._actions for o in a.option_strings}
        assert {"-v", "--verbose", "-q", "--quiet"} <= options, name


def test_quiet_prints_nothing_and_still_writes_run_log(cli, figure2_yaml, tmp_path):
    code, out, err = cli("run", figure2_yaml, "--out", tmp_path, "-q", *SHORT)
    assert code == 0 and out == "" and err == ""
    log = (tmp_path / "run.log").read_text()
    assert "engine generated (every block's equations trace)" in log
    assert "ok at t = 0.2 s after 200 steps" in log


def test_default_is_quiet_on_stderr_and_verbose_says_what_is_done(cli, figure2_yaml,
                                                                  tmp_path):
    code, out, err = cli("run", figure2_yaml, "--out", tmp_path, *SHORT)
    assert code == 0 and "ok: t_end = 0.2 s" in out and err == ""
    code, _, err = cli("-v", "run", figure2_yaml, "--out", tmp_path, "--force", *SHORT)
    assert code == 0 and "cosim: INFO: " in err and "engine generated" in err
    code, _, err = cli("run", figure2_yaml, "--out", tmp_path, "--force", "-vv", *SHORT)
    assert code == 0 and "cosim: INFO: cosim.solvers.run: " in err     # -vv: who said it


def test_validate_quiet_prints_nothing_when_all_is_well(cli, figure2_yaml):
    assert cli("validate", figure2_yaml, "--quiet")[1:] == ("", "")


def test_reproduce_quiet_prints_nothing_and_still_writes(cli, tmp_path):
    code, out, err = cli("reproduce", "--out", tmp_path, "--only", "12", "--t-end", "0.5",
                         "-q")
    assert code == 0 and out == "" and err == ""
    assert (tmp_path / "fig12.png").exists() and (tmp_path / "report.md").exists()


@pytest.mark.needs_cc
def test_fmu_messages_go_to_run_log(cli, tmp_path):
    fmus = build_fmus(tmp_path / "fmus", "filter_cs")
    diagram = load_written(fmus, """
simulation: {t_end: 0.5, step: 0.001}
blocks:
  src: {type: constant, value: [1.0]}
  f:
    type: fmu
    path: filter_cs.fmu
    inputs: {u: [u]}
    outputs: {y: [y], yd: [yd]}
    parameters: {k: 2.0, T: 0.02, d: 0.5, fail_time: 0.2}
connections:
  - [src.y, f.u]
""", "fail.yaml")
    code, _, err = cli("run", diagram.file, "--out", tmp_path / "out")
    assert code == 4 and len(err.strip().splitlines()) == 1       # the failure, once
    log = (tmp_path / "out" / "run.log").read_text()
    assert "cosim.fmi: FMU filter_cs.fmu [error]: filter failed on purpose: fail_time = " \
           "0.2 s reached" in log
    code, _, err = cli("run", diagram.file, "--out", tmp_path / "out", "--force", "-v")
    assert "filter failed on purpose" in err.splitlines()[-2]     # -v: on the console too
