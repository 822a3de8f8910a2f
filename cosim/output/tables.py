"""The results table of a run folder in one of three formats, written and read back.

- ``csv``: ``results.csv``, text, ``%.<precision>g`` per value (``Results.write_csv``);
- ``csv.gz``: ``results.csv.gz``, the same bytes gzip-compressed (level 1: fast, about
  2.4x smaller on figure2); numpy's ``loadtxt`` and pandas' ``read_csv`` read it as it is;
- ``parquet``: ``results.parquet`` (pyarrow, the optional ``parquet`` extra), every column
  a float64 stored exactly whatever the precision (byte-stream split, zstd); the fastest
  to write (0.04 s of CPU for 20 000 rows x 60 columns, CSV 0.6 s).

``Results.read`` finds whichever of the three a folder holds (``table_file``) and gives
back exactly the numbers written: the decimal values of the text formats (the nearest
float64 to each, as written), or the floats themselves.
"""
from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np

from cosim.core.errors import RunFolderError, UsageError

#: the table's file name in each format, in the order ``table_file`` looks for them
TABLE_FILES = {"csv": "results.csv", "csv.gz": "results.csv.gz",
               "parquet": "results.parquet"}
FORMATS = tuple(TABLE_FILES)
#: gzip's level for results.csv.gz: 1 compresses figure2's table to 41 % in ~40 ms; 6 (the
#: default of gzip) to 37 % in about 5x the time
GZIP_LEVEL = 1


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
        # no time stamp or file name in the gzip header: the same run, the same bytes
        with open(path, "wb") as raw, \
                gzip.GzipFile(filename="", fileobj=raw, mode="wb", compresslevel=GZIP_LEVEL,
                              mtime=0) as packed:
            packed.writelines(results.csv_bytes(precision))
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
