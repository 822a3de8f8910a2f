"""Zip archives from someone else (FMUs, SSPs): every member checked before anything is
extracted, and extraction confined to its folder.

``check_members`` refuses a member whose name would leave the extraction folder (an
absolute name, a drive letter, a ``..`` part, a backslash, a NUL), a symbolic-link member,
and sizes over the limits of ``cosim.core.limits`` (one member, all members, the number of
members, the compression ratio of a large member). ``extract_members`` writes members under
a folder the caller made for them, never following a link and never writing past a
member's declared size. The ``fail`` callback turns a problem into the caller's error type
(``FmuError``, ``SspError``), so the message names the file as its readers do.
"""
from __future__ import annotations

import os
import re
import stat
import zipfile
from pathlib import Path
from typing import Callable, Iterable

from cosim.core.limits import MIB, how_to_raise, limit

Fail = Callable[[str], Exception]
_DRIVE = re.compile(r"^[A-Za-z]:")
_CHUNK = 1 << 20


def member_problem(info: zipfile.ZipInfo) -> str | None:
    """Why the member ``info`` may not be extracted, or None (a name that stays inside its
    folder, a regular file or folder)."""
    name = info.orig_filename
    shown = repr(name)
    if "\0" in name:
        return f"member {shown}: its name holds a NUL character"
    if "\\" in name:
        return f"member {shown}: its name holds a backslash (zip names use '/')"
    if name.startswith("/"):
        return f"member {shown}: an absolute name (it would be written outside the folder " \
               f"it is extracted to)"
    if _DRIVE.match(name):
        return f"member {shown}: a drive letter in its name"
    if ".." in name.split("/"):
        return f"member {shown}: a '..' in its name (it would be written outside the " \
               f"folder it is extracted to)"
    mode = info.external_attr >> 16
    if info.create_system == 3 and mode and stat.S_IFMT(mode) not in (0, stat.S_IFREG,
                                                                        stat.S_IFDIR):
        kind = "a symbolic link" if stat.S_ISLNK(mode) else "not a regular file"
        return f"member {shown}: {kind}; only files and folders are extracted"
    return None


def check_members(archive: zipfile.ZipFile, fail: Fail,
                  members: Iterable[str] | None = None) -> list[zipfile.ZipInfo]:
    """Check every member of ``archive`` (names, kinds, count) and the sizes of
    ``members`` (default: all), before anything is extracted; return the ZipInfos of
    ``members``. Raises ``fail(problem)``."""
    infos = archive.infolist()
    if len(infos) > limit("archive_members"):
        raise fail(f"has {len(infos)} members {how_to_raise('archive_members')}")
    for info in infos:
        problem = member_problem(info)
        if problem:
            raise fail(problem)
    chosen = infos if members is None else [archive.getinfo(m) for m in members]
    total = 0
    for info in chosen:
        check_size(info, fail)
        total += info.file_size
        if total > limit("archive_bytes"):
            raise fail(f"its members expand to more than {limit('archive_bytes')} bytes "
                       f"{how_to_raise('archive_bytes')}")
    return chosen


def check_size(info: zipfile.ZipInfo, fail: Fail) -> None:
    """The member's uncompressed size and compression ratio within their limits."""
    if info.file_size > limit("member_bytes"):
        raise fail(f"member {info.filename!r}: {info.file_size} bytes uncompressed "
                   f"{how_to_raise('member_bytes')}")
    ratio = info.file_size // max(info.compress_size, 1)
    if info.file_size > MIB and ratio > limit("compression_ratio"):
        raise fail(f"member {info.filename!r}: compressed {ratio} to 1 (a zip bomb?) "
                   f"{how_to_raise('compression_ratio')}")


def read_member(archive: zipfile.ZipFile, name: str, fail: Fail,
                limit_name: str = "xml_bytes") -> bytes:
    """The member ``name``, refused if larger than the limit ``limit_name`` (checked on the
    declared size, before reading)."""
    info = archive.getinfo(name)
    if info.file_size > limit(limit_name):
        raise fail(f"member {name!r}: {info.file_size} bytes {how_to_raise(limit_name)}")
    check_size(info, fail)
    return archive.read(name)


def extract_members(path: str | Path, folder: str | Path, fail: Fail,
                    members: Iterable[str] | None = None) -> None:
    """Check the archive at ``path`` and write ``members`` (default: all) under ``folder``
    (which the caller made, empty), never outside it, never through a link."""
    folder = Path(folder)
    with zipfile.ZipFile(path) as archive:
        for info in check_members(archive, fail, members):
            parts = [p for p in info.filename.split("/") if p not in ("", ".")]
            if not parts:
                continue
            target = folder.joinpath(*parts)
            if info.is_dir():
                _make_folders(folder, parts)
                continue
            _make_folders(folder, parts[:-1])
            _write_member(archive, info, target, fail)


def _make_folders(root: Path, parts: list[str]) -> None:
    current = root
    for part in parts:
        current = current / part
        if current.is_symlink():                     # nothing in the archive makes one
            raise OSError(f"{current} is a symbolic link")
        current.mkdir(exist_ok=True)


def _write_member(archive: zipfile.ZipFile, info: zipfile.ZipInfo, target: Path,
                  fail: Fail) -> None:
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    try:
        descriptor = os.open(target, flags, 0o644)
    except FileExistsError:
        raise fail(f"member {info.filename!r}: appears twice in the archive") from None
    written = 0
    with os.fdopen(descriptor, "wb") as out, archive.open(info) as source:
        while chunk := source.read(_CHUNK):
            written += len(chunk)
            if written > info.file_size:             # zipfile stops there; be sure
                raise fail(f"member {info.filename!r}: longer than its declared size")
            out.write(chunk)


def private_folder(folder: Path) -> Path:
    """``folder`` made if missing, and kept private (mode 0700: only the user may read,
    write or plant files there); a cache of extracted archives or compiled libraries.
    A folder owned by another user is refused (OSError)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    info = folder.stat()
    if hasattr(os, "getuid") and info.st_uid != os.getuid():
        raise OSError(f"{folder} belongs to another user; cosim keeps its cache private")
    if stat.S_IMODE(info.st_mode) & 0o077:
        os.chmod(folder, 0o700)
    return folder
