"""The user's cache folder, and the small C libraries cosim builds there on first use.

``$COSIM_CACHE``, else ``~/.cache/cosim/compiled``, holds compiled diagrams, extracted
SSPs, pint's parsed definitions and two helper libraries (the CSV formatter, the ME stage
calls). A library is loaded only if its bytes still have the sha256 recorded beside it
when it was built (``<library>.sha256``), in a folder kept private (0700): a library
changed or planted since is built again, never loaded (docs/security.md).
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Sequence

from cosim.core.archives import private_folder


def cache_root() -> Path:
    """``$COSIM_CACHE``, else ``~/.cache/cosim/compiled`` (not made here)."""
    return Path(os.environ.get("COSIM_CACHE", Path.home() / ".cache" / "cosim" / "compiled"))


def library_digest(library: Path) -> str:
    """The sha256 of a library's bytes (hex)."""
    return hashlib.sha256(library.read_bytes()).hexdigest()


def trusted(library: Path) -> bool:
    """Whether ``library`` is the one built here: its content hash is the one written
    beside it when it was built."""
    recorded = library.with_name(library.name + ".sha256")
    try:
        return recorded.read_text().strip() == library_digest(library)
    except OSError:
        return False


def install_library(built: Path, library: Path) -> None:
    """``built`` renamed to ``library`` with its hash recorded first, each file by an
    atomic rename (a concurrent reader sees all or nothing; a concurrent builder writes
    the same bytes)."""
    recorded = built.with_name(built.name + ".sha256")
    recorded.write_text(library_digest(built) + "\n")
    recorded.replace(library.with_name(library.name + ".sha256"))
    built.replace(library)


def helper_library(name: str, source: bytes, suffix: str = ".so",
                   include_dirs: Sequence[Path] = (), key: bytes = b"") -> Path:
    """The library ``<cache>/<name>/<name>-<hash><suffix>`` compiled from the C
    ``source`` (the hash of the source, the compiler and ``key``), built on first use and
    checked by its recorded hash on every later one. Raises CosimError (no compiler, the
    build failed) or OSError (an unwritable or foreign cache)."""
    from cosim.core.toolchain import compile_shared_library, find_c_compiler
    compiler = find_c_compiler()
    digest = hashlib.sha256(source + " ".join(compiler).encode() + key).hexdigest()[:16]
    folder = private_folder(cache_root() / name)
    library = folder / f"{name}-{digest}{suffix}"
    if library.is_file() and trusted(library):
        return library
    source_path = folder / f"{name}-{digest}-{os.getpid()}.c"
    building = folder / f"{name}-{digest}-{os.getpid()}{suffix}"
    source_path.write_bytes(source)
    try:
        compile_shared_library([source_path], building, list(include_dirs), counted=False)
        install_library(building, library)
    finally:
        source_path.unlink(missing_ok=True)
        building.unlink(missing_ok=True)
    return library
