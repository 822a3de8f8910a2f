"""Output locations: checked before any work, claimed by one run at a time, written
atomically, and never left by a file name.

The policy for ``--out`` (the same for ``cosim run``, ``reproduce`` and ``sweep``):

- the folder must be creatable and writable, and not a file (nor under one): checked before
  the run starts (``OutputError``, exit 2);
- one run at a time: a run holds an exclusive lock on ``.cosim.lock`` in the folder while it
  writes; a second run into the same folder is refused at once (the lock is the kernel's
  ``flock``, released when the process ends, however it ends);
- a folder that already holds files is refused unless ``--force`` (``sweep`` also takes
  ``--resume``); with ``--force``, the files the earlier cosim run wrote there (listed in its
  ``.cosim-files``) are removed first, so the folder never mixes two runs; other files are
  left alone;
- every file is written to a temporary name in the same folder, then renamed over the final
  name, so a reader never sees half a file.

The policy for a single output file (``-o`` of ``import-ssp``, ``export-fmu``,
``export-ssp``, ``schema``, ``draw``, ``plot``, ``sweep-plot``, and their default names),
``check_output_file``: an existing file is refused unless ``--force``; a symbolic link, a
FIFO, a device or a folder is refused even with ``--force``; so is a path inside cosim's own
package; the file is written atomically (``write_atomic``: a temporary made with
``O_EXCL`` in the same folder, then renamed, which replaces a name and never follows it).

Nothing is deleted through a link: ``--force`` removes an earlier run's files with
``unlink(name, dir_fd=...)`` relative to the folder opened with ``O_NOFOLLOW``, and only
regular files (``lstat``), never a file under a linked subfolder.
"""
from __future__ import annotations

import fcntl
import json
import os
import stat
import tempfile
from pathlib import Path
from typing import Callable, Iterable

from cosim.core.errors import OutputError

LOCK_NAME = ".cosim.lock"
MANIFEST_NAME = ".cosim-files"


def check_writable_folder(folder: Path, what: str = "--out") -> None:
    """OutputError unless ``folder`` is a folder, or can be made as one, that we can write."""
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{what} {folder}: exists and is not a folder")
    inside = _inside_package(folder)
    if inside is not None:
        raise OutputError(f"{what} {folder}: is inside cosim's own package ({inside}); "
                          f"write it elsewhere")
    existing = _nearest_existing(folder)
    if not existing.is_dir():
        raise OutputError(f"{what} {folder}: {existing} is a file, not a folder")
    try:                       # by trying: permissions, a read-only file system, root
        descriptor, probe = tempfile.mkstemp(prefix=".tmp-probe-", dir=existing)
    except OSError as error:
        raise OutputError(f"{what} {folder}: cannot write in {existing} "
                          f"({error.strerror})") from None
    os.close(descriptor)
    os.unlink(probe)


#: cosim's own package folder and the block library beside it: never an output
PACKAGE_FOLDERS = (Path(__file__).resolve().parents[1], Path(__file__).resolve().parents[2]
                   / "blocks")


def check_writable_file(path: Path, what: str = "-o") -> None:
    """OutputError unless a file can be written at ``path``: not a folder, a link, a FIFO
    or a device, not inside cosim's package, its folder creatable and writable (an existing
    regular file may be replaced: ``check_output_file`` refuses that without --force)."""
    path = Path(path)
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        info = None
    except OSError as error:
        raise OutputError(f"{what} {path}: cannot be checked ({error.strerror})") from None
    if info is not None:
        if stat.S_ISLNK(info.st_mode):
            raise OutputError(f"{what} {path}: is a symbolic link; cosim does not write "
                              f"through links (remove it, or name the file it points to)")
        if stat.S_ISDIR(info.st_mode):
            raise OutputError(f"{what} {path}: is a folder; give the file to write")
        if not stat.S_ISREG(info.st_mode):
            raise OutputError(f"{what} {path}: is not a regular file (a FIFO, a socket or a "
                              f"device); cosim writes only regular files")
        if not os.access(path, os.W_OK):
            raise OutputError(f"{what} {path}: exists and is not writable")
    inside = _inside_package(path)
    if inside is not None:
        raise OutputError(f"{what} {path}: is inside cosim's own package ({inside}); "
                          f"write it elsewhere")
    check_writable_folder(path.parent if str(path.parent) else Path("."), what=f"{what} {path}:"
                          " its folder")


def check_output_file(path: str | Path, force: bool = False, what: str = "-o") -> Path:
    """The single-file output policy (see the module's docstring): ``check_writable_file``,
    and an existing file refused unless ``force``. Returns the path; checked before any
    work starts."""
    path = Path(path)
    check_writable_file(path, what)
    if os.path.lexists(path) and not force:
        raise OutputError(f"{what} {path}: already exists; add --force to replace it, or "
                          f"choose another file")
    return path


def _inside_package(path: Path) -> Path | None:
    resolved = path.absolute().resolve()
    for folder in PACKAGE_FOLDERS:
        if resolved == folder or folder in resolved.parents:
            return folder
    return None


def _nearest_existing(path: Path) -> Path:
    path = path.absolute()
    while not path.exists():
        path = path.parent
    return path


def plain_file_name(name: str) -> bool:
    """Whether ``name`` names a file in its folder only: no folder parts, no '..', no
    leading dot, not empty."""
    return bool(name) and "/" not in name and "\\" not in name and not name.startswith(".") \
        and name not in ("..", ".") and "\0" not in name


def confined(folder: Path, name: str) -> Path:
    """``folder / name``; OutputError if ``name`` would leave ``folder``."""
    if not plain_file_name(name):
        raise OutputError(f"file name {name!r} must be a plain name inside {folder}")
    return folder / name


def write_atomic(path: Path, write: Callable[[Path], None]) -> Path:
    """Call ``write`` on a temporary path in ``path``'s folder, then rename it to ``path``
    (keeping the suffix, so writers that go by it still work). Returns ``path``."""
    if os.path.islink(path):
        raise OutputError(f"{path}: is a symbolic link; cosim does not replace or write "
                          f"through links")
    descriptor, name = tempfile.mkstemp(prefix=".tmp-", suffix=f"-{path.name}",
                                        dir=path.parent if str(path.parent) else ".")
    os.close(descriptor)                    # made by us (O_EXCL): no planted name followed
    temporary = Path(name)
    try:
        write(temporary)
        os.replace(temporary, path)         # replaces the name; never follows a link there
    finally:
        if os.path.lexists(temporary):
            temporary.unlink()
    return path


class OutputFolder:
    """A claimed output folder: checked, locked, and emptied of an earlier run's files with
    ``force``. Use as a context manager around the run and its writing."""

    def __init__(self, folder: str | Path, force: bool = False, what: str = "--out",
                 allow_existing: Iterable[str] = ()):
        self.path = Path(folder)
        self.force = force
        self.what = what
        self.allow_existing = set(allow_existing)   # names that may be there (resume)
        self._lock = None
        self._created = False
        self._recorded = False
        self._adopted: list[Path] = []

    def __enter__(self) -> "OutputFolder":
        self.claim()
        return self

    def __exit__(self, kind, error, trace) -> None:
        self.release()
        if kind is not None and not self._recorded:
            self._undo()

    def _undo(self) -> None:
        """After an error before anything was written: leave no trace (the files adopted,
        the lock file, and the folder if this claim made it and it is empty)."""
        try:
            for path in self._adopted:
                path.unlink(missing_ok=True)
            (self.path / LOCK_NAME).unlink(missing_ok=True)
            if self._created and not any(self.path.iterdir()):
                self.path.rmdir()
        except OSError:
            pass

    def check(self) -> None:
        """What ``claim`` refuses, checked without writing anything (before a long set-up);
        ``claim`` checks again under the lock."""
        check_writable_folder(self.path, self.what)
        if self.path.is_dir() and not self.force:
            self._check_contents()

    def claim(self) -> None:
        """Check, create and lock the folder; refuse one in use or holding files."""
        check_writable_folder(self.path, self.what)
        self._created = not self.path.exists()
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self._lock = open_no_follow(self.path / LOCK_NAME, "a")
        except OSError as error:
            raise OutputError(f"{self.what} {self.path}: cannot write: {error.strerror}") \
                from None
        if self.path.is_symlink():
            self._lock.close()
            raise OutputError(f"{self.what} {self.path}: is a symbolic link; cosim does not "
                              f"write through links")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            self._lock = None
            raise OutputError(f"{self.what} {self.path}: another cosim run is writing into "
                              f"this folder; wait for it, or choose another {self.what}") \
                from None
        try:
            self._check_contents()
        except OutputError:
            self.release()
            raise

    def _check_contents(self) -> None:
        links = sorted(p.name for p in self.path.iterdir() if p.is_symlink())
        if links:
            raise OutputError(f"{self.what} {self.path}: holds a symbolic link ({links[0]}); "
                              f"cosim neither writes nor deletes through links in an output "
                              f"folder: remove it, or choose another {self.what}")
        present = sorted(p.name for p in self.path.iterdir()
                         if p.name not in (LOCK_NAME, MANIFEST_NAME)
                         and p.name not in self.allow_existing and not p.name.startswith(".tmp-"))
        if not present:
            return
        if not self.force:
            shown = ", ".join(present[:3]) + (", ..." if len(present) > 3 else "")
            raise OutputError(f"{self.what} {self.path}: already holds files ({shown}); add "
                              f"--force to replace an earlier run's results, or choose "
                              f"another {self.what}")
        self.remove_earlier_run()

    def remove_earlier_run(self) -> None:
        """Remove the files an earlier run listed in the manifest (only inside the folder)."""
        manifest = self.path / MANIFEST_NAME
        if not manifest.exists():
            return
        try:
            names = json.loads(manifest.read_text())
        except (OSError, ValueError):
            names = []
        for name in names if isinstance(names, list) else []:
            parts = Path(str(name)).parts
            if not parts or any(not plain_file_name(p) for p in parts):
                continue                       # never outside the folder
            remove_regular_file(self.path, parts)
        manifest.unlink()

    def adopt(self, path: Path) -> None:
        """A file this run writes as it goes (its log): in the manifest, and removed if the
        run ends in an error before its results are written."""
        self._adopted.append(Path(path))

    def record(self, written: Iterable[Path]) -> None:
        """Write the manifest: the files this run wrote (and those adopted), relative to
        the folder."""
        self._recorded = True
        names = sorted({str(Path(p).relative_to(self.path))
                        for p in [*written, *self._adopted]})
        write_atomic(self.path / MANIFEST_NAME,
                     lambda path: path.write_text(json.dumps(names, indent=0) + "\n"))

    def release(self) -> None:
        """Let go of the lock (the lock file stays: removing it would race a new claim)."""
        if self._lock is not None:
            fcntl.flock(self._lock, fcntl.LOCK_UN)
            self._lock.close()
            self._lock = None


def remove_regular_file(folder: Path, parts: tuple[str, ...]) -> bool:
    """Remove ``folder/<parts>`` if it is a regular file reached without following any
    link (each subfolder opened with ``O_NOFOLLOW``, the file unlinked by ``dir_fd``);
    a link, at the end or on the way, is left alone. Returns whether a file was removed."""
    flags = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_NOFOLLOW", 0)
    try:
        descriptor = os.open(folder, flags)
    except OSError:
        return False
    try:
        for part in parts[:-1]:
            try:
                inner = os.open(part, flags, dir_fd=descriptor)
            except OSError:                  # a link (ELOOP), missing, not a folder
                return False
            os.close(descriptor)
            descriptor = inner
        try:
            info = os.lstat(parts[-1], dir_fd=descriptor)
        except OSError:
            return False
        if not stat.S_ISREG(info.st_mode):
            return False
        os.unlink(parts[-1], dir_fd=descriptor)
        return True
    finally:
        os.close(descriptor)


def open_no_follow(path: Path, mode: str = "w", encoding: str = "utf-8"):
    """A text file opened for writing (``w``) or appending (``a``) at ``path``; a symbolic
    link, a FIFO or a device there is an OutputError, never written through (``O_NOFOLLOW``,
    and ``O_NONBLOCK`` so a FIFO does not hang the open)."""
    flags = os.O_WRONLY | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | os.O_NONBLOCK
    flags |= os.O_APPEND if mode == "a" else os.O_TRUNC
    if os.path.islink(path):
        raise OutputError(f"{path}: is a symbolic link; cosim does not write through links")
    try:
        descriptor = os.open(path, flags, 0o644)
    except OSError as error:              # ELOOP: a link planted since the check; ENXIO
        raise OutputError(f"{path}: cannot write ({error.strerror})") from None
    if not stat.S_ISREG(os.fstat(descriptor).st_mode):
        os.close(descriptor)
        raise OutputError(f"{path}: is not a regular file (a FIFO or a device); cosim "
                          f"writes only regular files")
    os.set_blocking(descriptor, True)
    return os.fdopen(descriptor, mode, encoding=encoding)
