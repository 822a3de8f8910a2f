"""cosim sweep --batch N: the cases N at a time per Dask task (run_batch), the same table
as the sweep run case by case, a diverging case its own row, and a bad --batch."""
from __future__ import annotations

import pytest

from cosim.sweep.batched import run_batch_rows
from cosim.sweep.runner import dask_client
from cosim.sweep.table import read_table

pytestmark = [pytest.mark.needs_cc, pytest.mark.slow]

SHORT = ["--set", "simulation.t_end=0.5", "--set", "metrics.max_abs_error_after_5s.from=0.2"]
SHORT_OVERRIDES = {"simulation.t_end": 0.5, "metrics.max_abs_error_after_5s.from": 0.2}
SAMPLES = ["--sample", "6", "--uniform", "plant.m2=0.5,1.5", "--normal", "vsc.phi=0.1,0.02",
           "--seed", "3"]
VARYING = {"case", "wall_s", "worker"}


@pytest.fixture(scope="module")
def scheduler():
    with dask_client(workers=2) as client:
        yield client.scheduler.address


def _rows(folder):
    columns, rows = read_table(folder / "results.csv")
    return columns, {int(r["case"]): r for r in rows}


def test_batched_sweep_gives_the_table_of_the_case_by_case_sweep(figure2_yaml, cli, tmp_path,
                                                                  scheduler):
    one, batched = tmp_path / "one", tmp_path / "batched"
    assert cli("sweep", figure2_yaml, *SAMPLES, *SHORT, "--out", one,
               "--scheduler", scheduler)[0] == 0
    code, stdout, _ = cli("sweep", figure2_yaml, *SAMPLES, *SHORT, "--out", batched,
                          "--batch", "4", "--scheduler", scheduler)
    assert code == 0 and stdout.startswith("6 cases: 6 ok")
    columns_one, rows_one = _rows(one)
    columns_batched, rows_batched = _rows(batched)
    assert columns_batched == columns_one
    assert sorted(rows_batched) == list(range(6))
    for case, row in rows_one.items():
        assert {k: v for k, v in rows_batched[case].items() if k not in VARYING} == \
            {k: v for k, v in row.items() if k not in VARYING}


def test_a_diverging_case_is_its_own_row(figure2_yaml):
    rows = run_batch_rows(str(figure2_yaml), SHORT_OVERRIDES, [7, 8],
                          [{"plant.m2": 1.0}, {"plant.m2": 1e300}])
    assert [r["case"] for r in rows] == [7, 8]
    assert [r["status"] for r in rows] == ["ok", "diverged"]
    assert rows[0]["rms_error[0]"] is not None and rows[1]["rms_error[0]"] is None
    assert rows[1]["at_s"] == pytest.approx(0.001)


def test_bad_batch_size_is_refused(figure2_yaml, cli, tmp_path):
    code, _, stderr = cli("sweep", figure2_yaml, *SAMPLES, "--batch", "0",
                          "--out", tmp_path / "x")
    assert code == 2 and "--batch must be >= 1" in stderr
    assert not (tmp_path / "x").exists()
