"""Output locations (cosim.output.folder): atomic writes, names kept inside the folder, the
manifest an earlier run left, and the lock."""
from __future__ import annotations

import fcntl
import json

import pytest

from cosim.core.errors import OutputError
from cosim.output.folder import (
    LOCK_NAME,
    MANIFEST_NAME,
    OutputFolder,
    confined,
    plain_file_name,
    write_atomic,
)


def test_a_writer_that_fails_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "results.csv"
    path.write_text("the earlier, complete file")

    def half(temporary):
        temporary.write_text("half a fi")
        raise OSError("disk full")
    with pytest.raises(OSError, match="disk full"):
        write_atomic(path, half)
    assert path.read_text() == "the earlier, complete file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.csv"]


def test_the_temporary_name_keeps_the_suffix(tmp_path):
    seen = []
    write_atomic(tmp_path / "plot.png", lambda t: (seen.append(t.name), t.write_text("x")))
    assert seen[0].startswith(".tmp-") and seen[0].endswith("plot.png")
    assert (tmp_path / "plot.png").read_text() == "x"


@pytest.mark.parametrize("name, plain", [("tracking", True), ("step-response_2", True),
                                         ("sub/dir", False), ("../../x", False), ("..", False),
                                         (".hidden", False), ("", False), ("a\\b", False)])
def test_plain_file_names(name, plain, tmp_path):
    assert plain_file_name(name) is plain
    if not plain:
        with pytest.raises(OutputError, match="must be a plain name"):
            confined(tmp_path, name)


def test_force_removes_only_the_earlier_runs_files_inside_the_folder(tmp_path):
    out, outside = tmp_path / "out", tmp_path / "outside.txt"
    out.mkdir()
    outside.write_text("not ours")
    for name in ("results.csv", "old.png", "mine.txt"):
        (out / name).write_text(name)
    (out / MANIFEST_NAME).write_text(json.dumps(["results.csv", "old.png", "../outside.txt",
                                                 str(outside)]))
    with OutputFolder(out, force=True) as folder:
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME, "mine.txt"]
        write_atomic(out / "results.csv", lambda t: t.write_text("new"))
        folder.record([out / "results.csv"])
    assert outside.read_text() == "not ours"
    assert json.loads((out / MANIFEST_NAME).read_text()) == ["results.csv"]


def test_the_lock_is_released_when_the_claim_ends(tmp_path):
    out = tmp_path / "out"
    with OutputFolder(out):
        with pytest.raises(OutputError, match="another cosim run"):
            OutputFolder(out, force=True).claim()
    with open(out / LOCK_NAME) as lock:         # free: this takes it at once
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)


def test_an_error_before_anything_is_written_leaves_no_folder(tmp_path):
    out = tmp_path / "new" / "out"
    with pytest.raises(RuntimeError):
        with OutputFolder(out):
            raise RuntimeError("the run could not start")
    assert not out.exists()
