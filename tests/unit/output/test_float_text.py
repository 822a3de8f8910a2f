"""The C float formatter writes exactly the bytes of Python's "%.<p>g" (and the Python
fallback is used, with the same bytes, when no C compiler is found)."""
from __future__ import annotations

import numpy as np
import pytest

from cosim.output import float_text
from cosim.output.results import Results


def _hard_values() -> np.ndarray:
    rng = np.random.default_rng(26)
    powers = 10.0 ** np.arange(-323, 309)
    parts = [rng.integers(0, 2**64, 40000, dtype=np.uint64).view(np.float64),   # any bits
             rng.standard_normal(20000) * 10.0 ** rng.integers(-320, 308, 20000),
             np.round(rng.standard_normal(10000) * 1e4) / 2.0 ** rng.integers(0, 12, 10000),
             powers, -powers, np.nextafter(powers, 0), np.nextafter(powers, np.inf),
             np.array([0.0, -0.0, np.inf, -np.inf, np.nan, -np.nan, 5e-324, -5e-324,
                       2.2250738585072014e-308, 2.225073858507201e-308,
                       1.7976931348623157e308, 0.5, 1.5, 2.5, -2.5, 9.9999995e5, 9.999995,
                       1e-5, 1e-4, 9.9999995e-5, 123456.5, 1234565.0, 0.125, 1e16, 1e15]),
             np.arange(5000) * 1e-3]
    for digits in (1, 3, 6, 9, 12, 15):                 # halfway at `digits` digits
        mantissa = rng.integers(10 ** (digits - 1), 10 ** digits, 2000) + 0.5
        parts.append(mantissa * 10.0 ** rng.integers(-30, 30, 2000))
    return np.concatenate(parts)


@pytest.mark.needs_cc
@pytest.mark.parametrize("precision", range(1, 18))
def test_c_formatter_writes_pythons_bytes(precision):
    assert float_text.library() is not None
    values = _hard_values()
    table = values[: len(values) // 4 * 4].reshape(-1, 4)
    expected = b"".join(float_text.python_rows(table, max(precision, 12), precision))
    got = b"".join(float_text.csv_rows(table, max(precision, 12), precision))
    assert got == expected
    assert got.count(b"\n") == table.shape[0]


def _table_results() -> Results:
    rng = np.random.default_rng(1)
    return Results(time=np.arange(5000) * 1e-3,
                   signals={"a.y": rng.standard_normal((5000, 3)) * 1e-7,
                            "b.y": rng.standard_normal((5000, 2)) * 1e9})


@pytest.mark.parametrize("precision", (3, 6, 17))
def test_without_a_compiler_the_same_bytes_come_from_python(tmp_path, monkeypatch, precision):
    results = _table_results()
    results.write_csv(tmp_path / "c.csv", precision)
    monkeypatch.setenv("CC", "no-such-compiler-anywhere")
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    float_text.library.cache_clear()
    try:
        assert float_text.library() is None
        results.write_csv(tmp_path / "python.csv", precision)
    finally:
        float_text.library.cache_clear()
    assert (tmp_path / "python.csv").read_bytes() == (tmp_path / "c.csv").read_bytes()
    names, table = results.columns()
    row = ",".join([f"%.{max(precision, 12)}g"] + [f"%.{precision}g"] * 5) + "\n"
    today = ",".join(names) + "\n" + "".join(row % tuple(r) for r in table.tolist())
    assert (tmp_path / "c.csv").read_text() == today        # the formatter before this one


def test_read_gives_back_exactly_what_is_written(tmp_path):
    results = _table_results()
    results.write_csv(tmp_path / "results.csv", 6)
    back = Results.read(tmp_path)
    names, table = results.columns()
    written = np.array([[float(("%.12g" if j == 0 else "%.6g") % v) for j, v in enumerate(r)]
                        for r in table.tolist()])
    assert np.array_equal(back.columns()[1], written)


def test_empty_and_single_row_tables():
    for table in (np.zeros((0, 3)), np.array([[1.0, -2.5e-300, np.nan]])):
        assert b"".join(float_text.csv_rows(table, 12, 6)) == \
            b"".join(float_text.python_rows(table, 12, 6))
