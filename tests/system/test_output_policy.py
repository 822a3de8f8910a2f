"""One policy for every output file: an existing file refused unless --force, a link, a
FIFO, a device or a path inside the package refused even with --force, written atomically;
--force never deletes or writes through a link (cosim.output.folder)."""
from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

import cosim
from cosim.core.errors import OutputError
from cosim.output.folder import MANIFEST_NAME, OutputFolder, write_atomic
from tests.hostile import refused

SMALL = """\
simulation: {t_end: 0.05, step: 0.01, error_estimate: none}
blocks:
  c: {type: constant, value: [1.0]}
  g: {type: gain, k: 2.0}
connections:
  - [c.y, g.u]
"""


@pytest.fixture
def small(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(SMALL)
    return path


def commands(small: Path, target: Path) -> dict[str, list]:
    """Each command writing one file, with ``target`` as its output (every refusal comes
    before any work, so the rest of the command line need not be runnable)."""
    return {"schema": ["schema", "-o", target],
            "draw": ["draw", small, "-o", target],
            "export-fmu": ["export-fmu", small, "--block", "g", "-o", target],
            "export-ssp": ["export-ssp", small, "-o", target],
            "import-ssp": ["import-ssp", small.with_suffix(".ssp"), "-o", target]}


SUFFIX = {"schema": ".json", "draw": ".svg", "export-fmu": ".fmu", "export-ssp": ".ssp",
          "import-ssp": ".yaml"}


@pytest.mark.parametrize("command", list(SUFFIX))
def test_an_existing_file_is_refused_without_force(tmp_path, cli, small, command):
    target = tmp_path / f"out{SUFFIX[command]}"
    target.write_text("the user's file")
    refused(cli(*commands(small, target)[command]), r"already exists; add --force to replace")
    assert target.read_text() == "the user's file"


@pytest.mark.parametrize("command", list(SUFFIX))
def test_a_symbolic_link_is_refused_even_with_force(tmp_path, cli, small, command):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    target = tmp_path / f"out{SUFFIX[command]}"
    target.symlink_to(victim)
    refused(cli(*commands(small, target)[command], "--force"), r"is a symbolic link")
    assert victim.read_text() == "precious" and target.is_symlink()


@pytest.mark.parametrize("command", ["schema", "draw", "export-fmu"])
def test_a_fifo_or_a_device_is_refused(tmp_path, cli, small, command):
    fifo = tmp_path / f"pipe{SUFFIX[command]}"
    os.mkfifo(fifo)
    refused(cli(*commands(small, fifo)[command], "--force"), r"is not a regular file")
    if command == "schema":
        refused(cli("schema", "-o", "/dev/null", "--force"), r"is not a regular file")


def test_a_path_inside_the_package_is_refused(cli, small):
    inside = Path(cosim.__file__).parent / "schema-out.json"
    refused(cli("schema", "-o", inside), r"inside cosim's own package")
    assert not inside.exists()
    folder = Path(cosim.__file__).parent / "runs-here"
    refused(cli("run", small, "--out", folder), r"--out .*runs-here: is inside cosim's own")
    assert not folder.exists()


def test_force_replaces_atomically_and_draw_says_where_it_wrote(tmp_path, cli, small,
                                                                  monkeypatch):
    target = tmp_path / "s.json"
    target.write_text("old")
    code, _, err = cli("schema", "-o", target, "--force")
    assert code == 0, err and json.loads(target.read_text())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json", "small.yaml"]
    monkeypatch.chdir(tmp_path)
    code, out, err = cli("draw", small)
    assert code == 0, err
    assert "small.svg" in out and "in the current folder" in out
    refused(cli("draw", small), r"small\.svg: already exists")


def test_plot_refuses_a_planted_link_in_a_received_run_folder(tmp_path, cli, small):
    run = tmp_path / "run"
    assert cli("run", small, "--out", run)[0] == 0
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (run / "plot-g.y.png").symlink_to(victim)
    refused(cli("plot", run, "g.y", "--force"), r"plot-g\.y\.png: is a symbolic link")
    assert victim.read_text() == "precious"


def test_force_never_deletes_through_a_linked_subfolder(tmp_path, cli, small):
    run, home = tmp_path / "received", tmp_path / "home"
    home.mkdir()
    (home / "thesis.tex").write_text("years of work")
    run.mkdir()
    (run / "plots").symlink_to(home)
    (run / "results.csv").write_text("t\n")
    (run / MANIFEST_NAME).write_text(json.dumps(["results.csv", "plots/thesis.tex"]))
    refused(cli("run", small, "--out", run, "--force"), r"holds a symbolic link \(plots\)")
    assert (run / "results.csv").exists()                 # refused before removing anything
    OutputFolder(run, force=True).remove_earlier_run()    # and the removal by itself:
    assert (home / "thesis.tex").read_text() == "years of work"   # not through the link
    assert not (run / "results.csv").exists()


def test_a_planted_run_log_link_is_refused(tmp_path, cli, small):
    run = tmp_path / "received"
    run.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (run / "run.log").symlink_to(victim)
    refused(cli("run", small, "--out", run, "--force"), r"holds a symbolic link \(run\.log\)")
    assert victim.read_text() == "precious"


def test_a_link_at_the_final_name_is_not_replaced(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (tmp_path / "results.csv").symlink_to(victim)
    with pytest.raises(OutputError, match="is a symbolic link"):
        write_atomic(tmp_path / "results.csv", lambda path: path.write_text("new"))
    assert victim.read_text() == "precious" and (tmp_path / "results.csv").is_symlink()


def test_a_planted_temporary_name_is_not_followed(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (tmp_path / f".tmp-{os.getpid()}-results.csv").symlink_to(victim)   # the old name
    write_atomic(tmp_path / "results.csv", lambda path: path.write_text("new"))
    assert victim.read_text() == "precious"
    assert (tmp_path / "results.csv").read_text() == "new"
