"""The C toolchain: finding the compiler and compiling generated C.

In cosim.core so that every layer can compile: generated C (cosim.codegen, FMU export,
compiled runs) and the results' float formatter (cosim.output.float_text).
``cosim.codegen.toolchain`` re-exports it under its former name.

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
                           include_dirs: Sequence[Path], optimisation: str = "-O2",
                           counted: bool = True) -> None:
    """``cc -O2 -fPIC -shared -fvisibility=hidden`` the sources into ``target`` (-lm only).

    Each source is compiled to an object file in its own compiler process, all at once
    (the generated model and loop of a large diagram are two large files: on two cores
    they compile side by side), then linked; the same translation units, so the same code
    as one command. ``optimisation`` replaces -O2 (-O1 for very large models: the
    floating-point operations are the same at any level, -ffp-contract=off and no
    -ffast-math). ``counted`` False leaves ``COMPILES`` alone (the project's own helper
    library, not a diagram's code)."""
    if counted:
        COMPILES["count"] += 1
    compiler = find_c_compiler()
    flags = [optimisation if flag == "-O2" else flag for flag in CFLAGS if flag != "-shared"]
    includes = [f"-I{d}" for d in include_dirs]
    objects = [target.with_name(f"{target.name}.{k}.o") for k in range(len(sources))]
    try:
        jobs = [_start(compiler + flags + includes + ["-c", str(source), "-o", str(obj)])
                for source, obj in zip(sources, objects)]
        for job in jobs:
            _finish(job, compiler)
        _finish(_start(compiler + [flag for flag in CFLAGS if flag in ("-fPIC", "-shared")]
                       + [str(o) for o in objects] + ["-o", str(target), "-lm"]), compiler)
    finally:
        for obj in objects:
            obj.unlink(missing_ok=True)


def _start(command: list[str]) -> subprocess.Popen:
    """The compiler running ``command`` (its messages captured)."""
    try:
        return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
    except OSError as error:
        raise ExportError(f"the C compiler could not be run ({command[0]}): {error}") from None


def _finish(job: subprocess.Popen, compiler: list[str]) -> None:
    """Wait for the compiler; ExportError with its first error line if it failed."""
    try:
        _, stderr = job.communicate(timeout=300)
    except subprocess.TimeoutExpired:
        job.kill()
        job.communicate()
        raise ExportError(f"the C compiler ({compiler[0]}) took more than 300 s") from None
    if job.returncode != 0:
        first = next((line for line in stderr.splitlines() if "error" in line),
                     stderr.strip().splitlines()[0] if stderr.strip() else "")
        raise ExportError(f"the C compiler failed ({compiler[0]}, status {job.returncode}): "
                          f"{first}")
