"""The C toolchain: finding the compiler and compiling generated C.

Both users of generated C (FMU export and compiled runs) build with the same flags, so a
compiled run and an exported FMU compute with the same floating-point operations:
``-ffp-contract=off`` keeps the compiler from fusing a multiply and an add, which would
round differently from Python.
"""
from __future__ import annotations

import os
import shlex
import shutil
import subprocess
from pathlib import Path
from typing import Sequence

from cosim.core.errors import ExportError

CFLAGS = ("-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-ffp-contract=off", "-std=c99")


def find_c_compiler() -> list[str]:
    """The C compiler command: $CC if set, else cc, gcc or clang on PATH."""
    chosen = os.environ.get("CC")
    if chosen:
        command = shlex.split(chosen)
        if not command or shutil.which(command[0]) is None:
            raise ExportError(f"no C compiler found: CC={chosen!r} is not on PATH")
        return command
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return [name]
    raise ExportError("no C compiler found: install one (cc, gcc or clang) or set CC; "
                      "FMU export compiles the generated C code")


#: how many times this process has run the C compiler (``compile_shared_library``): a
#: sweep over tunable parameters compiles once per diagram structure (tests count it)
COMPILES = {"count": 0}


def compile_shared_library(sources: Sequence[Path], target: Path,
                           include_dirs: Sequence[Path]) -> None:
    """``cc -O2 -fPIC -shared -fvisibility=hidden`` the sources into ``target`` (-lm only)."""
    COMPILES["count"] += 1
    command = find_c_compiler() + list(CFLAGS) + [f"-I{d}" for d in include_dirs] \
        + [str(s) for s in sources] + ["-o", str(target), "-lm"]
    try:
        result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    except OSError as error:
        raise ExportError(f"the C compiler could not be run ({command[0]}): {error}") from None
    if result.returncode != 0:
        first = next((line for line in result.stderr.splitlines() if "error" in line),
                     result.stderr.strip().splitlines()[0] if result.stderr.strip() else "")
        raise ExportError(f"the C compiler failed ({command[0]}, status {result.returncode}): "
                          f"{first}")
