"""Results of a run: time, recorded signals as arrays by name, and the summary."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from cosim.core.errors import CosimError, RunFolderError
from cosim.core.signals import parse_signal
from cosim.output.csv_metadata import read_units

#: how many signals the short repr names before "..."
REPR_SIGNALS = 6

#: significant digits with which every float64 is written and read back bit for bit
EXACT_PRECISION = 17
#: significant digits of ``Results.write_csv`` unless asked (the file's format since the
#: first release: tests/system/test_engine_digests.py holds its digests)
CSV_PRECISION = 12
#: the time column is never written with fewer digits (t_k = t0 + k h stays distinct)
TIME_PRECISION = 12


@dataclass
class Results:
    """Recorded signals on the communication grid.

    ``results["plant.q"]`` is an array (samples, 2); ``results["plant.q[1]"]`` one column;
    ``results.time`` the sample times in s. ``summary`` holds status, timing and metrics;
    ``units`` the unit of each recorded signal (from its port; "" when it has none).
    ``events`` (hybrid runs): one (time s, block, kind, function) per event handled, kind
    ``zero_crossing`` (function: the crossing's name) or ``time`` (``next_time_event``); at
    an event's time ``time`` has two rows, the values just before and just after it.
    ``aliases``: a subsystem's ports by the signal each names (``ctrl1.u`` ->
    ``ctrl1.sat.y``, from the diagram; summary.json's ``aliases``): ``results["ctrl1.u"]``
    is ``results["ctrl1.sat.y"]``, slices composed.
    """

    time: np.ndarray
    signals: dict[str, np.ndarray]
    summary: dict[str, Any] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    events: list[tuple[float, str, str, str]] = field(default_factory=list)
    aliases: dict[str, str] = field(default_factory=dict)

    def resolve(self, name: str) -> str:
        """``name`` with a subsystem port alias replaced by the signal it names (slices
        composed; an alias of an alias followed); other names unchanged."""
        for _ in range(len(self.aliases) + 1):
            if name in self.signals:
                return name
            ref = parse_signal(name)
            target = self.aliases.get(f"{ref.block}.{ref.port}")
            if target is None:
                return name
            inner = parse_signal(target)
            if ref.is_slice:
                offset = inner.start or 0
                inner = type(inner)(inner.block, inner.port, offset + ref.start,
                                    offset + ref.stop)
            name = str(inner)
        return name

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.signals:
            return self.signals[name]
        name = self.resolve(name)
        if name in self.signals:
            return self.signals[name]
        ref = parse_signal(name)
        whole = f"{ref.block}.{ref.port}"
        if whole not in self.signals:
            raise KeyError(f"signal '{name}' was not recorded (recorded: "
                           f"{', '.join(self.signals)})")
        values = self.signals[whole]
        if not ref.is_slice:
            return values
        if ref.stop == ref.start + 1:
            return values[:, ref.start]
        return values[:, ref.start:ref.stop]

    def __contains__(self, name: str) -> bool:
        try:
            self[name]
        except (KeyError, CosimError):
            return False
        return True

    @property
    def status(self) -> str:
        """``ok``, ``diverged`` or ``failed`` (from the summary)."""
        return self.summary.get("status", "ok")

    def unit(self, name: str) -> str:
        """The unit of signal ``name`` (a whole port or an element of one); "" if none."""
        name = self.resolve(name)
        if name in self.units:
            return self.units[name]
        return self.units.get(str(parse_signal(name)).split("[")[0], "")

    def to_dict(self) -> dict[str, np.ndarray]:
        """``{"time": ..., "<block>.<port>": ...}``: every array by name (not copied)."""
        return {"time": self.time, **self.signals}

    def time_span(self) -> str:
        """``0..20 s`` (or ``no samples``)."""
        if not len(self.time):
            return "no samples"
        return f"{self.time[0]:g}..{self.time[-1]:g} s"

    def __repr__(self) -> str:
        shown = [f"{name}[{values.shape[1]}]" + (f" {self.units[name]}" if
                                                  self.units.get(name) else "")
                 for name, values in list(self.signals.items())[:REPR_SIGNALS]]
        if len(self.signals) > REPR_SIGNALS:
            shown.append(f"... {len(self.signals) - REPR_SIGNALS} more")
        return (f"<Results {self.status}: {self.time_span()}, {len(self.time)} samples, "
                f"signals: {', '.join(shown) or 'none'}>")

    def _repr_html_(self) -> str:
        """A notebook's view: status, time span, signals with units, metrics."""
        from cosim.output.html import results_html
        return results_html(self)

    def columns(self) -> tuple[list[str], np.ndarray]:
        """Column names (``time``, then ``<block>.<port>[i]``) and the table."""
        names = ["time"]
        parts = [self.time[:, None]]
        for signal, values in self.signals.items():
            names += [f"{signal}[{i}]" for i in range(values.shape[1])]
            parts.append(values)
        return names, np.hstack(parts)

    def write_csv(self, path: Path, precision: int = CSV_PRECISION) -> None:
        """results.csv: a header (``time``, ``<block>.<port>[i]``), then one row per point,
        each value as ``%.<precision>g`` (the time column with at least 12 digits);
        ``precision`` 17 (``EXACT_PRECISION``) writes every number exactly, so that
        ``Results.read`` gives back the run's own floats bit for bit. The same bytes as
        ``np.savetxt`` with that format, at C speed where a C compiler is found
        (``cosim.output.float_text``; else Python's ``%``, the same bytes)."""
        with open(path, "wb") as file:
            file.writelines(self.csv_bytes(precision))

    def write_csv_to(self, stream, precision: int = CSV_PRECISION) -> None:
        """``write_csv``'s text into an open text ``stream``."""
        for block in self.csv_bytes(precision):
            stream.write(block.decode("utf-8"))

    def csv_bytes(self, precision: int = CSV_PRECISION) -> Iterator[bytes]:
        """``write_csv``'s bytes in blocks: the header line, then blocks of rows."""
        if not 1 <= precision <= EXACT_PRECISION:
            raise ValueError(f"precision must be 1..{EXACT_PRECISION} significant digits, "
                             f"not {precision}")
        from cosim.output.float_text import csv_rows
        names, table = self.columns()
        yield (",".join(names) + "\n").encode("utf-8")
        yield from csv_rows(table, max(precision, TIME_PRECISION), precision)

    def write_events(self, path: Path) -> None:
        """events.csv: time, block, kind, function; one line per event."""
        lines = ["time,block,kind,function"]
        lines += [f"{t:.17g},{block},{kind},{function}" for t, block, kind, function in
                  self.events]
        path.write_text("\n".join(lines) + "\n")

    def write_summary(self, path: Path) -> None:
        path.write_text(json.dumps(self.summary, indent=2, default=jsonable) + "\n")

    @classmethod
    def read(cls, folder: str | Path) -> "Results":
        """The results of a finished run from its folder (results.csv, results.csv.gz or
        results.parquet, and summary.json): exactly the numbers the table holds; the units
        from summary.json, else from the table's ``-metadata.json``."""
        from cosim.output.tables import read_table, table_file
        folder = Path(folder)
        table_path = table_file(folder)
        names, table = read_table(table_path)
        if names[:1] != ["time"] or table.shape[1] != len(names):
            raise RunFolderError(f"{table_path}: expected a 'time' column then one column "
                                 f"per signal element")
        summary = _read_summary(folder / "summary.json")
        units = {**read_units(table_path), **summary.get("units", {})}
        return cls(time=table[:, 0], signals=_group_columns(names[1:], table[:, 1:]),
                   summary=summary, units=units,
                   events=_read_events(folder / "events.csv"),
                   aliases=dict(summary.get("aliases", {})))


def _read_events(path: Path) -> list[tuple[float, str, str, str]]:
    """events.csv as (time, block, kind, function) tuples ([] if the run folder has none)."""
    if not path.is_file():
        return []
    events = []
    for number, line in enumerate(path.read_text().splitlines()[1:], 2):
        parts = line.split(",")
        try:
            events.append((float(parts[0]), parts[1], parts[2], parts[3]))
        except (ValueError, IndexError):
            raise RunFolderError(f"{path}:{number}: expected time,block,kind,function") \
                from None
    return events


def _read_summary(path: Path) -> dict[str, Any]:
    """summary.json as a dict ({} if the run folder has none)."""
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as error:
        raise RunFolderError(f"{path}: cannot read it: {error}") from None


def _group_columns(names: list[str], table: np.ndarray) -> dict[str, np.ndarray]:
    """Columns ``plant.q[0]``, ``plant.q[1]`` back into one array per signal ``plant.q``."""
    columns: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        columns.setdefault(name.split("[")[0], []).append(i)
    return {signal: table[:, index] for signal, index in columns.items()}


def signal_units(diagram, names: list[str]) -> dict[str, str]:
    """The unit of each recorded signal: its output port's, or else the unit of the input
    ports it feeds when they all agree (an unlabelled filter into ``plant.tau``: N.m)."""
    fed: dict[str, set[str]] = {}
    for connection in diagram.connections:
        target = diagram.blocks[connection.target.block]
        port = target.input_ports[target.input_index(connection.target.port)]
        source = f"{connection.source.block}.{connection.source.port}"
        fed.setdefault(source, set()).add(port.unit)
    units = {}
    for name in names:
        ref = parse_signal(name)
        block = diagram.blocks[ref.block]
        unit = block.output_ports[block.output_index(ref.port)].unit
        if not unit and len(fed.get(f"{ref.block}.{ref.port}", ())) == 1:
            unit = next(iter(fed[f"{ref.block}.{ref.port}"]))
        units[name] = unit
    return units


def jsonable(value: Any) -> Any:
    """A numpy scalar or array as the Python number or list JSON can hold (``json.dumps``'s
    ``default``)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


def assemble(names: list[str], time: list[float] | np.ndarray, wiring,
             records: list[list[list[list[float]]]], recorded: list[tuple[int, int, slice]]
             ) -> Results:
    """Build Results from per-step records (per block, per port, the output list)."""
    signals = {}
    for name, (block, port, elements) in zip(names, recorded):
        size = len(range(*elements.indices(wiring.blocks[block].output_ports[port].size)))
        if records:
            values = np.array([row[block][port][elements] for row in records], dtype=float)
        else:
            values = np.zeros((0, size))
        signals[name] = values.reshape(len(records), size)
    return Results(time=np.asarray(time, dtype=float), signals=signals)
