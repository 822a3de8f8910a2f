"""Shared fixtures: small diagrams written to temporary files, and CLI runs."""
from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from cosim.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
DIAGRAMS = ROOT / "diagrams"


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
