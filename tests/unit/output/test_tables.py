"""The results table's formats (cosim/output/tables.py): csv, csv.gz (the default of
``cosim run``) and parquet, each read back by ``Results.read`` as exactly the numbers
written."""
from __future__ import annotations

import gzip

import numpy as np
import pytest

from cosim.core.errors import RunFolderError, UsageError
from cosim.output.results import Results
from cosim.output.tables import (TABLE_FILES, check_format, deflate_module, table_file,
                                 write_gzip, write_table)
from cosim.output.writer import write_outputs


def _results() -> Results:
    rng = np.random.default_rng(1)
    return Results(time=np.arange(50) * 1e-3,
                   signals={"a.y": rng.standard_normal((50, 2)) * 1e-7,
                            "b.y": rng.standard_normal((50, 1)) * 1e5},
                   summary={"status": "ok"})


def _decimal(values: np.ndarray, digits: int) -> np.ndarray:
    return np.array([[float(f"%.{digits}g" % v) for v in row] for row in values.tolist()])


@pytest.mark.parametrize("table_format", ["csv", "csv.gz"])
@pytest.mark.parametrize("precision", [3, 6, 17])
def test_the_text_formats_read_back_exactly_the_decimals_written(tmp_path, table_format,
                                                                 precision):
    results = _results()
    write_table(results, tmp_path / TABLE_FILES[table_format], table_format, precision)
    back = Results.read(tmp_path)
    assert np.array_equal(back.time, _decimal(results.time[:, None], max(precision, 12))[:, 0])
    for name in results.signals:
        assert np.array_equal(back[name], _decimal(results[name], precision)), name
    if precision == 17:
        assert all(np.array_equal(back[n], results[n]) for n in results.signals)


def test_csv_gz_holds_the_csv_bytes_and_the_same_run_gives_the_same_file(tmp_path):
    results = _results()
    write_table(results, tmp_path / "results.csv", "csv", 6)
    write_table(results, tmp_path / "results.csv.gz", "csv.gz", 6)
    assert gzip.decompress((tmp_path / "results.csv.gz").read_bytes()) == \
        (tmp_path / "results.csv").read_bytes()
    first = (tmp_path / "results.csv.gz").read_bytes()
    write_table(results, tmp_path / "results.csv.gz", "csv.gz", 6)
    assert (tmp_path / "results.csv.gz").read_bytes() == first      # no time stamp


@pytest.mark.parametrize("prefer_isal", [True, False])
def test_either_deflate_writes_a_standard_gzip_of_the_same_text(tmp_path, prefer_isal):
    deflate = deflate_module(prefer_isal)
    blocks = list(_results().csv_bytes(6)) * 40          # several blocks, ~100 kB
    write_gzip(blocks, tmp_path / "t.csv.gz", deflate)
    packed = (tmp_path / "t.csv.gz").read_bytes()
    assert packed[:4] == b"\x1f\x8b\x08\x00"              # gzip, deflate, no name
    assert packed[4:8] == b"\x00" * 4                      # time stamp 0
    assert gzip.decompress(packed) == b"".join(blocks)
    with gzip.open(tmp_path / "t.csv.gz", "rb") as stream:  # what numpy's loadtxt opens
        assert stream.read() == b"".join(blocks)
    assert len(packed) < 0.6 * len(b"".join(blocks))


def test_isal_is_the_deflate_where_it_is_installed():
    isal_zlib = pytest.importorskip("isal.isal_zlib")
    assert deflate_module() is isal_zlib
    import zlib
    assert deflate_module(prefer_isal=False) is zlib


def test_parquet_stores_every_float_whatever_the_precision(tmp_path):
    pytest.importorskip("pyarrow")
    results = _results()
    written = write_outputs(results, _NoDiagram(), tmp_path, plots=False, precision=3,
                            table_format="parquet")
    assert [p.name for p in written] == ["results.parquet", "results.parquet-metadata.json",
                                        "summary.json"]
    back = Results.read(tmp_path)
    assert np.array_equal(back.time, results.time)
    assert all(np.array_equal(back[n], results[n]) for n in results.signals)
    assert back.summary["results_format"] == "parquet"


def test_write_outputs_writes_csv_gz_by_default(tmp_path):
    written = write_outputs(_results(), _NoDiagram(), tmp_path, plots=False)
    assert [p.name for p in written] == ["results.csv.gz", "results.csv.gz-metadata.json",
                                        "summary.json"]
    assert table_file(tmp_path).name == "results.csv.gz"


def test_an_unknown_format_or_a_folder_without_a_table_is_a_one_line_error(tmp_path):
    with pytest.raises(UsageError, match="unknown results format 'xlsx'"):
        check_format("xlsx")
    with pytest.raises(RunFolderError, match="no results.csv, results.csv.gz or "
                                             "results.parquet"):
        Results.read(tmp_path)
    (tmp_path / "results.csv.gz").write_bytes(b"not gzip")
    with pytest.raises(RunFolderError, match="results.csv.gz: cannot read it"):
        Results.read(tmp_path)


def test_cli_run_format_parquet_and_csv(figure2_yaml, cli, tmp_path):
    pytest.importorskip("pyarrow")
    for table_format in ("parquet", "csv"):
        out = tmp_path / table_format
        code, _, err = cli("run", figure2_yaml, "--out", out, "--format", table_format,
                           "--set", "simulation.t_end=0.05", "-q")
        assert code == 0, err
        assert table_file(out).name == TABLE_FILES[table_format]
        assert len(Results.read(out).time) == 51


def test_cli_run_unknown_format_is_refused_before_the_run(figure2_yaml, cli, tmp_path):
    code, _, err = cli("run", figure2_yaml, "--out", tmp_path / "x", "--format", "xlsx")
    assert code == 2 and err.count("\n") == 1 and "xlsx" in err
    assert not (tmp_path / "x").exists()


class _NoDiagram:
    plots: list = []
