"""A table of floats as CSV text, each value exactly as ``"%.<p>g" % value`` writes it, at
C speed.

``float_text.c`` is compiled on first use (``cosim.core.toolchain``, the project's C
toolchain, not counted in its ``COMPILES``) into ``$COSIM_CACHE`` (else
~/.cache/cosim/compiled) under a hash of its source and the compiler, and called by
ctypes over blocks of rows: about 0.2 s of CPU for 20 000 rows x 60 columns at 6 digits,
where Python's ``%`` takes 0.6-1 s. Without a C compiler, or where the C library cannot
be built or loaded, or where the C locale's decimal point is not ``.``, the same bytes
come from Python's ``%`` (``python_rows``): the two are tested to agree byte for byte.
"""
from __future__ import annotations

import ctypes
import functools
import logging
from importlib import resources
from typing import Iterator

import numpy as np

from cosim.core.cache import helper_library
from cosim.core.errors import CosimError

log = logging.getLogger(__name__)

#: rows formatted per call of the C function (bounds the text held at once: ~4 MB at 60
#: columns)
BLOCK_ROWS = 2048
#: bytes a value may take in the C function's buffer (``-1.2345678901234567e-308,`` is 25)
VALUE_BYTES = 32


@functools.lru_cache(maxsize=None)
def library() -> ctypes.CDLL | None:
    """The compiled formatter, built on first use; None where it cannot be (no compiler,
    the build failed, an unwritable cache): the caller then formats in Python."""
    try:
        source = resources.files("cosim.output").joinpath("float_text.c").read_bytes()
        target = helper_library("float_text", source)
        lib = ctypes.CDLL(str(target))
    except (CosimError, OSError) as error:
        log.debug("float_text: formatting in Python (%s)", error)
        return None
    lib.cosim_float_text_init.restype = None
    lib.cosim_float_text_init()                 # the power table, before any thread calls
    function = lib.cosim_format_rows
    function.restype = ctypes.c_long
    function.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_long, ctypes.c_int,
                         ctypes.c_int, ctypes.c_char_p, ctypes.c_long]
    return lib


def csv_rows(table: np.ndarray, first_precision: int, precision: int) -> Iterator[bytes]:
    """The rows of ``table`` (rows x columns) as CSV lines, in blocks of bytes: column 0
    as ``%.<first_precision>g``, the others ``%.<precision>g`` (1..17 digits)."""
    table = np.ascontiguousarray(table, dtype=np.float64)
    if table.ndim != 2 or table.shape[1] == 0:
        yield from python_rows(table, first_precision, precision)
        return
    lib = library()
    if lib is None:
        yield from python_rows(table, first_precision, precision)
        return
    rows, columns = table.shape
    capacity = min(rows, BLOCK_ROWS) * columns * VALUE_BYTES + 64
    buffer = ctypes.create_string_buffer(capacity)
    for start in range(0, rows, BLOCK_ROWS):
        block = table[start:start + BLOCK_ROWS]
        written = lib.cosim_format_rows(block.ctypes.data, block.shape[0], columns,
                                        first_precision, precision, buffer, capacity)
        if written < 0:                     # a locale with another decimal point
            yield from python_rows(table[start:], first_precision, precision)
            return
        yield ctypes.string_at(buffer, written)


def python_rows(table: np.ndarray, first_precision: int, precision: int) -> Iterator[bytes]:
    """``csv_rows``' bytes from Python's ``%`` formatting (the fallback, and the reference
    the C formatter is tested against)."""
    table = np.asarray(table, dtype=np.float64)
    if table.ndim != 2 or table.shape[1] == 0:
        if table.ndim == 2 and table.shape[0]:
            yield b"\n" * table.shape[0]
        return
    formats = [f"%.{first_precision}g"] + [f"%.{precision}g"] * (table.shape[1] - 1)
    row = ",".join(formats) + "\n"
    for start in range(0, table.shape[0], BLOCK_ROWS):
        block = table[start:start + BLOCK_ROWS].tolist()
        yield "".join([row % values for values in map(tuple, block)]).encode("ascii")
