"""Helpers of the hostile-input tests: crafted zip members, and the check that a refusal is
one line on stderr, exit status 2, no traceback."""
from __future__ import annotations

import stat
import zipfile
from pathlib import Path


def refused(result, pattern: str | None = None) -> str:
    """Assert that the cli fixture's (code, out, err) is a one-line refusal, exit 2, no
    traceback, and matches ``pattern``; return the line."""
    import re

    code, out, err = result
    assert code == 2, (code, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cosim: error: "), err
    assert "Traceback" not in err and "Traceback" not in out
    if pattern is not None:
        assert re.search(pattern, lines[0]), lines[0]
    return lines[0]


def zip_members(path: Path, members: dict[str, bytes | str], symlinks: dict[str, str] = {},
                compression: int = zipfile.ZIP_STORED) -> Path:
    """A zip of ``members`` (names written as given, even absolute or with '..') and of
    ``symlinks`` (member name -> link target, as Info-ZIP stores a link)."""
    with zipfile.ZipFile(path, "w", compression) as archive:
        for name, content in members.items():
            info = zipfile.ZipInfo(name)
            info.compress_type = compression
            info.external_attr = (stat.S_IFREG | 0o644) << 16
            archive.writestr(info, content)
        for name, target in symlinks.items():
            info = zipfile.ZipInfo(name)
            info.create_system = 3
            info.external_attr = (stat.S_IFLNK | 0o777) << 16
            archive.writestr(info, target)
    return path


def tree(folder: Path) -> set[str]:
    """Every path below ``folder``, relative (to check nothing new appeared)."""
    return {str(p.relative_to(folder)) for p in Path(folder).rglob("*")} if Path(folder).exists() \
        else set()
