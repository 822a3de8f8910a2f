"""The results table of a run folder in one of three formats, written and read back.

- ``csv``: ``results.csv``, text, ``%.<precision>g`` per value (``Results.write_csv``);
- ``csv.gz``: ``results.csv.gz``, the same bytes gzip-compressed (level 1: fast, about
  2.4x smaller on figure2); numpy's ``loadtxt`` and pandas' ``read_csv`` read it as it is.
  The deflate is Intel ISA-L's (python-isal, ``isal.isal_zlib``) where it is installed,
  ~3x faster than zlib at level 1 and as small, else zlib's: a standard gzip either way;
- ``parquet``: ``results.parquet`` (pyarrow, the optional ``parquet`` extra), every column
  a float64 stored exactly whatever the precision (byte-stream split, zstd); the fastest
  to write (0.04 s of CPU for 20 000 rows x 60 columns, CSV 0.6 s).

``Results.read`` finds whichever of the three a folder holds (``table_file``) and gives
back exactly the numbers written: the decimal values of the text formats (the nearest
float64 to each, as written), or the floats themselves.
"""
from __future__ import annotations

import gzip
import zlib
from pathlib import Path
from types import ModuleType

import numpy as np

from cosim.core.errors import RunFolderError, UsageError

#: the table's file name in each format, in the order ``table_file`` looks for them
TABLE_FILES = {"csv": "results.csv", "csv.gz": "results.csv.gz",
               "parquet": "results.parquet"}
FORMATS = tuple(TABLE_FILES)
#: gzip's level for results.csv.gz: 1 compresses figure2's table to 41 % in ~40 ms; 6 (the
#: default of gzip) to 37 % in about 5x the time (zlib's figures; ISA-L's level 1 is alike)
GZIP_LEVEL = 1
#: zlib's window bits for a gzip stream (header and CRC-32 trailer, no name, time stamp 0)
_GZIP_WBITS = 31


def deflate_module(prefer_isal: bool = True) -> ModuleType:
    """The zlib-like module results.csv.gz is compressed with: ``isal.isal_zlib`` (ISA-L,
    ~3x faster: 0.08 s against zlib's 0.22 s of CPU for 20 000 rows x 60 columns) where
    it is installed and ``prefer_isal``, else the standard library's ``zlib``."""
    if prefer_isal:
        try:
            from isal import isal_zlib
            return isal_zlib
        except ImportError:
            pass
    return zlib


def write_gzip(blocks, path: Path, deflate: ModuleType | None = None) -> None:
    """Write the byte ``blocks`` to ``path`` as one gzip member (level ``GZIP_LEVEL``, no
    file name, time stamp 0: the same bytes, the same file), compressed by ``deflate``
    (``deflate_module()`` when None)."""
    deflate = deflate or deflate_module()
    packer = deflate.compressobj(GZIP_LEVEL, deflate.DEFLATED, _GZIP_WBITS)
    with open(path, "wb") as raw:
        for block in blocks:
            raw.write(packer.compress(block))
        raw.write(packer.flush())


def check_format(table_format: str) -> None:
    """UsageError for an unknown format, or for parquet without pyarrow (before a run)."""
    if table_format not in TABLE_FILES:
        raise UsageError(f"unknown results format '{table_format}' (expected one of "
                         f"{', '.join(FORMATS)})")
    if table_format == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise UsageError("the parquet format needs pyarrow: pip install "
                             "'cosim[parquet]' (or pyarrow)") from None


def write_table(results, path: Path, table_format: str, precision: int) -> None:
    """Write ``results``' table (``Results.columns``) to ``path`` in ``table_format``;
    ``precision`` significant digits in the text formats (parquet stores every float)."""
    if table_format == "csv":
        results.write_csv(path, precision)
    elif table_format == "csv.gz":
        write_gzip(results.csv_bytes(precision), path)
    elif table_format == "parquet":
        _write_parquet(results, path)
    else:
        check_format(table_format)


def _write_parquet(results, path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq
    names, table = results.columns()
    columns = np.asfortranarray(table)            # each column contiguous: no copy below
    arrow = pa.table({name: columns[:, i] for i, name in enumerate(names)})
    # no dictionary (floats hardly repeat: trying costs 3x the write), the bytes of each
    # float split into streams (exponents together) before zstd: 0.04 s for 20 000 x 60
    pq.write_table(arrow, path, compression="zstd", use_dictionary=False,
                   column_encoding="BYTE_STREAM_SPLIT")


def table_file(folder: Path) -> Path:
    """The results table a run folder holds (RunFolderError if none)."""
    for name in TABLE_FILES.values():
        if (folder / name).is_file():
            return folder / name
    raise RunFolderError(f"{folder}: not a run folder (no results.csv, results.csv.gz or "
                         f"results.parquet)")


def read_table(path: Path) -> tuple[list[str], np.ndarray]:
    """Column names and the table (rows x columns) of a results file in any format."""
    try:
        if path.name.endswith(".parquet"):
            return _read_parquet(path)
        opener = gzip.open if path.name.endswith(".gz") else open
        with opener(path, "rt") as stream:
            names = stream.readline().strip().split(",")
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError, EOFError) as error:
        raise RunFolderError(f"{path}: cannot read it: {error}") from None
    return names, table


def _read_parquet(path: Path) -> tuple[list[str], np.ndarray]:
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise RunFolderError(f"{path}: reading parquet needs pyarrow (pip install "
                             f"'cosim[parquet]')") from None
    try:
        arrow = pq.read_table(path)
    except Exception as error:                  # pyarrow's own error types: unreadable
        raise RunFolderError(f"{path}: cannot read it: {error}") from None
    names = list(arrow.column_names)
    table = np.column_stack([arrow.column(name).to_numpy() for name in names]) \
        if names else np.zeros((0, 0))
    return names, np.asarray(table, dtype=float).reshape(arrow.num_rows, len(names))
