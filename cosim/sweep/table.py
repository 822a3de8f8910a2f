"""The results table of a sweep: one CSV row per finished case, written as cases end.

Columns: ``case`` (index in the sweep's case list), ``status`` (ok, diverged, failed),
``at_s`` (time of divergence or failure, s), ``message``, ``wall_s`` (the case's wall time
in its worker, s, loading included), ``worker`` (its Dask address), the swept values by path, then the metrics flattened
per element (``rms_error[0]``). A row is appended and flushed as soon as its case ends, so
a sweep that is interrupted keeps every finished case; a row with a column not seen before
makes the file be rewritten (atomically) with the wider header.
"""
from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path
from typing import Any, Iterable

FIXED_COLUMNS = ["case", "status", "at_s", "message", "wall_s", "worker"]


def format_cell(value: Any) -> str:
    """A cell's text: floats round-trip exactly (repr), None and NaN are empty."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    if isinstance(value, (int, str)):
        return str(value)
    return json.dumps(value)


class SweepTable:
    """The CSV table at ``path``; ``add`` writes a row through to the file at once."""

    def __init__(self, path: Path, columns: list[str], rows: list[dict[str, str]] | None = None):
        self.path = Path(path)
        self.columns = list(columns)
        self.rows: list[dict[str, str]] = rows or []
        self._rewrite()

    @classmethod
    def resume(cls, path: Path, columns: list[str]) -> "SweepTable":
        """Open an existing table, keeping its readable rows (a torn last line is dropped)."""
        found, rows = read_table(path) if Path(path).exists() else ([], [])
        merged = list(columns) + [c for c in found if c not in columns]
        return cls(path, merged, rows)

    def add(self, row: dict[str, Any]) -> None:
        """Add one case's row and write it to the file now."""
        cells = {key: format_cell(value) for key, value in row.items()}
        self.rows.append(cells)
        new = [key for key in cells if key not in self.columns]
        if new:
            self.columns += new
            self._rewrite()
            return
        with open(self.path, "a", newline="") as f:
            csv.DictWriter(f, self.columns).writerow(cells)
            f.flush()

    def finish(self) -> None:
        """Rewrite the table sorted by case."""
        self.rows.sort(key=lambda r: int(r["case"]))
        self._rewrite()

    def _rewrite(self) -> None:
        temporary = self.path.with_name(self.path.name + ".tmp")
        with open(temporary, "w", newline="") as f:
            writer = csv.DictWriter(f, self.columns)
            writer.writeheader()
            writer.writerows(self.rows)
            f.flush()
            os.fsync(f.fileno())
        os.replace(temporary, self.path)


def read_table(path: str | Path) -> tuple[list[str], list[dict[str, str]]]:
    """Columns and rows (dicts of cell text) of a sweep table; malformed rows are skipped."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, [])
        rows = [dict(zip(header, cells)) for cells in reader
                if len(cells) == len(header) and _is_case(cells[0])]
    return header, rows


def _is_case(text: str) -> bool:
    return text.isdigit()


def numbers(rows: Iterable[dict[str, str]], column: str) -> list[float]:
    """The column as floats; empty or non-numeric cells are NaN."""
    values = []
    for row in rows:
        try:
            values.append(float(row.get(column, "")))
        except ValueError:
            values.append(math.nan)
    return values
