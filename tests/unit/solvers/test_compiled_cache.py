"""The compiled engine's cache: private (0700), and a library loaded only if its content
hash is the one recorded when this cache compiled it (a planted one is compiled over)."""
from __future__ import annotations

import os
import stat
import subprocess
import sys

import pytest

from cosim.solvers.compiled import cache_folder

pytestmark = pytest.mark.needs_cc


def test_the_cache_is_made_private(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    folder.mkdir(mode=0o777)
    os.chmod(folder, 0o777)
    monkeypatch.setenv("COSIM_CACHE", str(folder))
    assert cache_folder() == folder
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700


@pytest.mark.slow
def test_a_planted_library_is_not_loaded(tmp_path, figure2_yaml, repo_root):
    """In processes of their own: a library is never changed under a process that loaded it."""
    environment = {**os.environ, "COSIM_CACHE": str(tmp_path / "cache"),
                   "PYTHONPATH": str(repo_root)}

    def run(out: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "cosim", "run", figure2_yaml, "--out",
                               tmp_path / out, "--engine", "compiled", "--set",
                               "simulation.t_end=0.1", "--set",
                               "simulation.error_estimate=none"],
                              env=environment, capture_output=True, text=True, timeout=600)
    assert run("first").returncode == 0
    [library] = list((tmp_path / "cache").glob("*/diagram.so"))
    planted = library.with_name("planted.so")
    planted.write_bytes(b"\x7fELF not what this cache compiled")
    os.replace(planted, library)                   # a new file, as an attacker would
    second = run("second")
    assert second.returncode == 0, second.stderr  # loading the planted bytes would fail
    assert "not the one recorded when it was compiled" in second.stderr
    assert library.read_bytes().startswith(b"\x7fELF") and b"not what" not in \
        library.read_bytes()
    assert (tmp_path / "first/results.csv.gz").read_bytes() == \
        (tmp_path / "second/results.csv.gz").read_bytes()
