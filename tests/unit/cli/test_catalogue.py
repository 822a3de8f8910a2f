"""The catalogue of bad inputs and faults, as a user meets them on the command line.

Each bad input: exit status 2, one line on stderr naming what is wrong (and the file and
line where there is one), no traceback, and nothing written into ``--out``. The cases
that must run (numbers written as YAML 1.2, t_start not 0, an --out to replace with
--force) check what was written.
"""
from __future__ import annotations

import csv
import fcntl
import gzip
import json
import os
from pathlib import Path

import pytest

SMALL = """
simulation: {t_end: 0.1, step: 0.001}
blocks:
  one: {type: constant, value: [1.0]}
  lag: {type: transfer_function, cutoff: 10.0, size: 1}
connections: [[one.y, lag.u]]
plots:
  response: {signals: [lag.y]}
"""


def small(**replace: str) -> str:
    """SMALL with text replaced: small(**{"cutoff: 10.0": "cutoff: .inf"})."""
    text = SMALL
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


#: (id, diagram text or None for SMALL, extra arguments, words the one line must hold)
BAD_RUNS = [
    # the settings: timing that cannot be honoured, sizes
    ("t_end infinite", small(**{"t_end: 0.1": "t_end: .inf"}), [], ["diagram.yaml:1:", "'t_end'", "finite"]),
    ("t_end NaN", small(**{"t_end: 0.1": "t_end: .nan"}), [], ["'t_end'", "finite"]),
    ("step infinite by --set", None, ["--set", "simulation.step=.inf"], ["--set simulation.step", "finite"]),
    ("step longer than the run", small(**{"step: 0.001": "step: 0.5"}), [], ["'step'", "longer than the run"]),
    ("step does not divide", small(**{"step: 0.001": "step: 0.03"}), [], ["does not divide", "t_end = 0.09"]),
    ("step zero", small(**{"step: 0.001": "step: 0"}), [], ["'step'", "must be > 0"]),
    ("t_end before t_start", small(**{"t_end: 0.1": "t_end: 0.1, t_start: 0.2"}), [], ["'t_end'", "greater than t_start"]),
    ("results too large", small(**{"t_end: 0.1": "t_end: 1.0e9"}), [], ["max_result_bytes", "24 TB", "1000000000001 points x 3 columns", "record_every"]),
    ("record_every zero", None, ["--set", "simulation.record_every=0"], ["record_every", ">= 1"]),
    ("unknown setting", small(**{"step: 0.001": "step: 0.001, stpe: 1"}), [], ["'stpe' is unknown"]),
    ("setting not a number", small(**{"step: 0.001": "step: fast"}), [], ["'step' must be a number"]),
    # parameters
    ("infinite parameter", small(**{"cutoff: 10.0": "cutoff: .inf"}), [], ["diagram.yaml:4:", "'cutoff'", "finite"]),
    ("NaN parameter", small(**{"cutoff: 10.0": "cutoff: .nan"}), [], ["'cutoff'", "NaN"]),
    ("negative cutoff", small(**{"cutoff: 10.0": "cutoff: -1"}), [], ["'cutoff'"]),
    ("unknown parameter", small(**{"size: 1}": "size: 1, gian: 2}"}), [], ["diagram.yaml:4:", "'gian'"]),
    ("parameter of the wrong type", small(**{"cutoff: 10.0": "cutoff: fast"}), [], ["'cutoff' must be a number"]),
    # names, wiring, sections
    ("block named with a dot", small(**{"  lag:": "  plant.x:", "lag.u": "plant.x.u",
                                        "[lag.y]": "[one.y]"}), [], ["diagram.yaml:4:", "block name 'plant.x'"]),
    ("unknown signal in record", SMALL + "record: [lag.y, nothere.y]\n", [], ["diagram.yaml:8:", "record:", "'nothere'"]),
    ("plot name with a folder", small(**{"  response:": "  sub/dir:"}), [], ["plots:", "'sub/dir'", "file name"]),
    ("plot name leaving --out", small(**{"  response:": "  ../../x:"}), [], ["plots:", "'../../x'"]),
    ("unknown block type", small(**{"transfer_function": "tranfer_function"}), [], ["diagram.yaml:4:", "unknown block type"]),
    ("unknown port", small(**{"[one.y, lag.u]": "[one.y, lag.v]"}), [], ["diagram.yaml:5:", "lag"]),
    ("size mismatch", small(**{"value: [1.0]": "value: [1.0, 2.0]"}), [], ["diagram.yaml:5:", "size mismatch"]),
    ("input not connected", small(**{"connections: [[one.y, lag.u]]": "connections: []"}), [], ["lag.u is not connected"]),
    ("unknown section", SMALL + "extras: 1\n", [], ["diagram.yaml:8:", "unknown section 'extras'"]),
    ("duplicate key", SMALL + "blocks: {}\n", [], ["duplicate key 'blocks'"]),
    ("YAML syntax error", SMALL + "connections: [[\n", [], ["YAML syntax error"]),
    ("not a mapping", "- just\n- a list\n", [], ["diagram.yaml:1:", "must be a mapping"]),
    # the command line
    ("--set without '='", None, ["--set", "lag.cutoff"], ["--set expects PATH=VALUE"]),
    ("--set on an unknown block", None, ["--set", "lga.cutoff=1"], ["no block 'lga'"]),
    ("--engine and --compiled", None, ["--engine", "generated", "--compiled"], ["not allowed with"]),
    ("engine that cannot run it", None, ["--set", "simulation.coupling=gauss-seidel", "--engine", "generated"], ["gauss-seidel"]),
]


@pytest.mark.parametrize("text, extra, words", [c[1:] for c in BAD_RUNS],
                         ids=[c[0] for c in BAD_RUNS])
def test_bad_input_is_one_line_exit_2_and_nothing_written(cli, write_yaml, tmp_path, text,
                                                          extra, words):
    path = write_yaml(SMALL if text is None else text)
    out = tmp_path / "out"
    code, stdout, err = cli("run", path, "--out", out, *extra)
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("cosim: error: "), err
    assert "Traceback" not in err and stdout == ""
    for word in words:
        assert word in err, (word, err)
    assert not out.exists()


def test_a_missing_file_and_a_binary_file_are_one_line(cli, tmp_path):
    code, _, err = cli("run", tmp_path / "none.yaml", "--out", tmp_path / "o")
    assert code == 2 and "none.yaml: no such file" in err and err.count("\n") == 1
    garbage = tmp_path / "garbage.yaml"
    garbage.write_bytes(bytes([0xFA, 0x00, 0xC3, 0x28]) * 50)
    code, _, err = cli("validate", garbage)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "garbage.yaml: not a text file" in err and "0xfa" in err
    code, _, err = cli("validate", tmp_path)
    assert code == 2 and "is a folder" in err


# -- numbers as a user writes them ---------------------------------------------------------
def test_scientific_notation_is_a_number_in_files_and_set(cli, write_yaml, tmp_path):
    path = write_yaml(small(**{"step: 0.001": "step: 5e-4", "cutoff: 10.0": "cutoff: 1.0e1"})
                      + "  # divergence_bound as in the README\n")
    out = tmp_path / "out"
    code, _, err = cli("run", path, "--out", out, "--set", "simulation.divergence_bound=1.0e6",
                       "--set", "simulation.t_end=1e-1")
    assert code == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["step"] == 5e-4 and summary["steps"] == 200
    code, _, err = cli("run", path, "--out", tmp_path / "mono", "--set",
                       "simulation.solver=monolithic", "--set", "simulation.rtol=1e-10")
    assert code == 0, err
    assert "rtol 1e-10" in json.loads((tmp_path / "mono" / "summary.json").read_text())["method"]


def test_t_end_is_the_end_time_whatever_t_start(cli, write_yaml, tmp_path):
    path = write_yaml(small(**{"t_end: 0.1": "t_start: 1.0, t_end: 1.1"}))
    for engine in ("generated", "interpreted"):
        out = tmp_path / engine
        assert cli("run", path, "--out", out, "--engine", engine)[0] == 0
        with gzip.open(out / "results.csv.gz", "rt") as f:
            times = [float(row[0]) for row in list(csv.reader(f))[1:]]
        assert times[0] == 1.0 and times[-1] == pytest.approx(1.1, abs=1e-12)
        assert len(times) == 101


# -- output locations ----------------------------------------------------------------------
def test_an_out_that_is_a_file_or_under_a_file_is_refused_before_the_run(cli, write_yaml,
                                                                         tmp_path):
    path = write_yaml(SMALL)
    a_file = tmp_path / "a_file"
    a_file.write_text("keep me")
    code, _, err = cli("run", path, "--out", a_file)
    assert code == 2 and f"--out {a_file}: exists and is not a folder" in err
    code, _, err = cli("run", path, "--out", a_file / "below")
    assert code == 2 and "is a file, not a folder" in err and err.count("\n") == 1
    assert a_file.read_text() == "keep me"


def test_an_out_that_cannot_be_written_is_refused(cli, write_yaml):
    code, _, err = cli("run", write_yaml(SMALL), "--out", "/sys/kernel/cosim-out")
    assert code == 2 and "cannot write in /sys/kernel" in err and err.count("\n") == 1


def test_an_out_holding_files_is_refused_unless_force(cli, write_yaml, tmp_path):
    path = write_yaml(SMALL)
    out = tmp_path / "out"
    assert cli("run", path, "--out", out, "--plots")[0] == 0
    before = gzip.open(out / "results.csv.gz", "rt").read()
    code, _, err = cli("run", path, "--out", out, "--set", "simulation.t_end=0.2")
    assert code == 2 and "already holds files" in err and "--force" in err
    assert gzip.open(out / "results.csv.gz", "rt").read() == before            # untouched
    # --force replaces the earlier run's files, here the plot it had and this run has not
    (out / "notes.txt").write_text("mine")
    renamed = write_yaml(small(**{"  response:": "  step_response:"}), "renamed.yaml")
    code, _, err = cli("run", renamed, "--out", out, "--force", "--plots", "--set",
                       "simulation.t_end=0.2")
    assert code == 0, err
    assert not (out / "response.png").exists() and (out / "step_response.png").exists()
    assert (out / "notes.txt").read_text() == "mine"                # not ours: left alone
    assert json.loads((out / "summary.json").read_text())["steps"] == 200
    assert sorted(json.loads((out / ".cosim-files").read_text())) == [
        "results.csv.gz", "results.csv.gz-metadata.json", "run.log", "step_response.png",
        "summary.json"]


def test_a_folder_another_run_is_writing_into_is_refused(cli, write_yaml, tmp_path):
    out = tmp_path / "busy"
    out.mkdir()
    with open(out / ".cosim.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)        # as a run in another process holds it
        code, _, err = cli("run", write_yaml(SMALL), "--out", out)
    assert code == 2 and "another cosim run is writing into this folder" in err
    assert sorted(p.name for p in out.iterdir()) == [".cosim.lock"]
    assert cli("run", write_yaml(SMALL), "--out", out)[0] == 0      # free again


def test_no_temporary_file_is_left_after_a_run(cli, write_yaml, tmp_path):
    out = tmp_path / "out"
    assert cli("run", write_yaml(SMALL), "--out", out, "--plots")[0] == 0
    assert sorted(p.name for p in out.iterdir()) == [
        ".cosim-files", ".cosim.lock", "response.png", "results.csv.gz",
        "results.csv.gz-metadata.json", "run.log", "summary.json"]


def test_reproduce_refuses_an_out_that_is_a_file_or_holds_files(cli, tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    code, _, err = cli("reproduce", "--out", a_file, "--only", "10")
    assert code == 2 and "exists and is not a folder" in err
    full = tmp_path / "full"
    full.mkdir()
    (full / "old.md").write_text("")
    code, _, err = cli("reproduce", "--out", full, "--only", "10", "--t-end", "0.01")
    assert code == 2 and "already holds files" in err and err.count("\n") == 1


def test_export_fmu_checks_its_output_before_compiling(cli, figure2_yaml, tmp_path):
    code, _, err = cli("export-fmu", figure2_yaml, "--block", "actuator", "-o", tmp_path)
    assert code == 2 and "is a folder; give the file to write" in err
    code, _, err = cli("export-fmu", figure2_yaml, "--block", "actuator", "-o",
                       "/sys/kernel/x.fmu")
    assert code == 2 and "cannot write in /sys/kernel" in err and err.count("\n") == 1


def test_sweep_refuses_a_scheduler_that_is_no_address(cli, figure2_yaml, tmp_path):
    code, stdout, err = cli("sweep", figure2_yaml, "--grid", "vsc.phi=1", "--out",
                            tmp_path / "s", "--scheduler", "notanaddress")
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "--scheduler notanaddress: cannot connect" in err


def test_sweep_refuses_a_folder_with_other_files_unless_force(cli, figure2_yaml, tmp_path):
    out = tmp_path / "s"
    out.mkdir()
    (out / "other.txt").write_text("")
    code, _, err = cli("sweep", figure2_yaml, "--grid", "vsc.phi=1", "--out", out,
                       "--scheduler", "tcp://127.0.0.1:1", "--timeout", "0.2")
    assert code == 2 and "already holds files" in err


def test_the_readme_lists_every_exit_status(repo_root):
    from cosim.cli import common
    readme = (repo_root / "README.md").read_text()
    for status in (common.EXIT_OK, common.EXIT_BAD_INPUT, common.EXIT_DIVERGED,
                   common.EXIT_FAILED, common.EXIT_INTERRUPTED, common.EXIT_TERMINATED):
        assert f"\n| {status} |" in readme, status


def test_the_readme_example_setting_loads(write_yaml):
    from cosim.loading.loader import load_diagram
    diagram = load_diagram(write_yaml(small(**{"step: 0.001": "step: 0.001, "
                                               "divergence_bound: 1.0e6"})))
    assert diagram.settings.divergence_bound == 1e6


def test_record_every_keeps_every_nth_point_and_the_last(cli, write_yaml, tmp_path):
    out = tmp_path / "out"
    code, _, err = cli("run", write_yaml(small(**{"step: 0.001": "step: 0.001, "
                                                  "record_every: 30"})), "--out", out)
    assert code == 0, err
    with gzip.open(out / "results.csv.gz", "rt") as f:
        times = [float(row[0]) for row in list(csv.reader(f))[1:]]
    assert times == pytest.approx([0.0, 0.03, 0.06, 0.09, 0.1])


def file_names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_draw_and_plot_check_their_output_before_any_work(cli, tmp_path, figure2_yaml):
    folder = tmp_path / "picture.svg"
    folder.mkdir()
    code, _, err = cli("draw", figure2_yaml, "-o", folder)
    assert code == 2 and err.count("\n") == 1 and "is a folder" in err
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):          # running as a user who writes anyway (root)
            pytest.skip("this user can write into a read-only folder")
        code, _, err = cli("draw", figure2_yaml, "-o", locked / "x.png")
        assert code == 2 and err.count("\n") == 1
    finally:
        locked.chmod(0o700)
