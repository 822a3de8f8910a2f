"""Shared fixtures: the repository's folders, small diagrams written to temporary files, and
CLI runs.

Paths are fixtures (``repo_root``, ``diagrams_dir``, ``figure2_yaml``, ``fmus_dir``), not
constants to import: test modules never import this file. Plain helper functions live in
helper modules imported normally (``tests.fmu_helpers``).

Markers (registered in pyproject.toml, ``--strict-markers``): ``slow`` (more than about
3 s on a 2-core machine, counting a module fixture the test needs), ``needs_cc`` (compiles C:
FMU export, the compiled engine, the test FMUs of tests/fmus/) and ``needs_fmutool`` (runs
the ``fmutool`` command of fmu-manipulation-toolbox).
"""
from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from cosim.cli.main import main


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository's root folder (the one holding cosim/, blocks/ and diagrams/)."""
    return Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def diagrams_dir(repo_root) -> Path:
    """The example diagrams: <repo>/diagrams."""
    return repo_root / "diagrams"


@pytest.fixture(scope="session")
def figure2_yaml(diagrams_dir) -> Path:
    """The paper's Figure 2 diagram: <repo>/diagrams/figure2.yaml."""
    return diagrams_dir / "figure2.yaml"


@pytest.fixture(scope="session")
def fmus_dir(repo_root) -> Path:
    """The FMUs of the swap-in diagrams and their recipe: <repo>/fmus."""
    return repo_root / "fmus"


@pytest.fixture
def write_yaml(tmp_path):
    """Write dedented YAML text to a file in tmp_path and return its path."""
    def write(text: str, name: str = "diagram.yaml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text).lstrip("\n"))
        return path
    return write


@pytest.fixture
def cli(capsys):
    """Run the cosim command; return (exit code, stdout, stderr)."""
    def run(*args: str):
        code = main([str(a) for a in args])
        captured = capsys.readouterr()
        return code, captured.out, captured.err
    return run
