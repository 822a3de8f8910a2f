"""Sources with switches (category sources): step, pulse, table, white_noise.

Their switches are time events (``next_time_event``): the master ends its step exactly at
each, and the level is a discrete state that ``on_event`` sets, so the value at the switch
time is the new one (a step's value at its own time is ``final``). white_noise is a
discrete block (``update`` at its sample instants, its draws the math namespace's
counter-based ``normal``). They run on the hybrid master (docs/master.md); their
equations trace (``on_event`` reads d, never t through Python; the switch times are only
read in ``next_time_event``, which is not traced), so all four also run on the generated
engine and export to FMUs. Times
are measured from t = 0: a switch at or before t = 0 has happened when the run starts.
"""
from __future__ import annotations

import bisect
import csv
import math
from pathlib import Path

from cosim.core.block import TIME_EVENT, Block, Param, Reset
from cosim.core.mathops import FLOAT_MATH

from blocks.lookup import interpolate


class Step(Block):
    """y = initial before ``time``, final from ``time`` on (a time event)."""

    type_name = "step"
    doc = "Step from `initial` to `final` at `time` (a time event). Output `y`."
    equations = "y(t) = initial for t < time, final for t >= time (final at t = time itself)"
    events = "The switch is a time event: the master's step ends exactly at `time`."
    example = {"time": 0.25, "initial": 0.0, "final": 1.0}
    params = (Param("time", "float", default=1.0, unit="s", doc="switch time"),
              Param("initial", "vector", default=[0.0], doc="value before the switch"),
              Param("final", "vector", default=[1.0], doc="value from the switch on"),
              Param("size", "int", default=None, minimum=1, structural=True,
                    doc="number of elements (default: the longer of initial, final)"))

    def configure(self) -> None:
        p = self.p
        n = p.size or max(len(p.initial), len(p.final))
        self.vector("initial", n)
        self.vector("final", n)
        self.add_output("y", n, depends_on=[])
        self.initial_discrete_state = list(p.final if p.time <= 0.0 else p.initial)

    def outputs(self, m, t, x, u, d):
        return [list(d)]

    def next_time_event(self, t):
        return self.p.time if t < self.p.time else None

    def on_event(self, m, t, x, u, d, event):
        return Reset(d=list(self.p.final)) if event == TIME_EVENT else None


class Pulse(Block):
    """A pulse train: amplitude for duty * period from delay + k period, else 0."""

    type_name = "pulse"
    doc = ("Pulse train: `amplitude` during the first `duty` fraction of each `period` from "
           "`delay` on, else 0 (time events at the edges). Output `y`.")
    equations = ("y(t) = amplitude if t >= delay and (t - delay) mod period < duty period, "
                 "else 0")
    events = "Every rising and falling edge is a time event."
    example = {"amplitude": 1.0, "period": 0.5, "duty": 0.25, "delay": 0.1}
    params = (Param("amplitude", "float", default=1.0, doc="value during the pulse"),
              Param("period", "float", default=1.0, minimum=0.0, exclusive_minimum=True,
                    unit="s", doc="pulse period"),
              Param("duty", "float", default=0.5, minimum=0.0, exclusive_minimum=True,
                    maximum=1.0, doc="fraction of the period the pulse is on, in (0, 1)"),
              Param("delay", "float", default=0.0, minimum=0.0, unit="s",
                    doc="time of the first rising edge"))

    def configure(self) -> None:
        if self.p.duty >= 1.0:
            raise self.fail("duty", f"must be < 1, got {self.p.duty:g}")
        self.add_output("y", 1, depends_on=[])
        self.initial_discrete_state = [self.p.amplitude if self.p.delay <= 0.0 else 0.0]

    def outputs(self, m, t, x, u, d):
        return [[d[0]]]

    def _edge(self, j: int) -> float:
        """Edge j: even j rising (delay + j/2 period), odd falling (+ duty period)."""
        p = self.p
        return p.delay + (j // 2) * p.period + (j % 2) * p.duty * p.period

    def _edge_at_or_after(self, t: float) -> int:
        p = self.p
        j = max(0, 2 * math.floor((t - p.delay) / p.period) - 2)
        while self._edge(j) < t:
            j += 1
        return j

    def next_time_event(self, t):
        j = self._edge_at_or_after(t)
        return self._edge(j) if self._edge(j) > t else self._edge(j + 1)

    def on_event(self, m, t, x, u, d, event):
        # every edge is one of the block's time events, in order: each one toggles the
        # level (amplitude <-> 0), written with m.where on d so that it traces
        if event != TIME_EVENT:
            return None
        amplitude = self.p.amplitude
        return Reset(d=[m.where(m.abs(d[0] - amplitude), amplitude, 0.0)])


def _read_csv(block: Block, path: str, columns) -> tuple[list[float], list[list[float]]]:
    """(times, rows) of a CSV file with a header row, first column time."""
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = [r for r in csv.reader(handle) if r and any(c.strip() for c in r)]
    except OSError as error:
        raise block.fail("file", f"cannot read '{path}': {error.strerror}") from None
    if len(rows) < 2:
        raise block.fail("file", f"'{path}' needs a header row and at least one data row")
    header = [h.strip() for h in rows[0]]
    wanted = header[1:] if columns is None else list(columns)
    missing = [c for c in wanted if c not in header[1:]]
    if missing:
        raise block.fail("columns", f"'{missing[0]}' is not a column of '{path}' (columns: "
                                    f"{', '.join(header[1:])})")
    picks = [header.index(c) for c in wanted]
    times, values = [], []
    for number, row in enumerate(rows[1:], start=2):
        try:
            times.append(float(row[0]))
            values.append([float(row[i]) for i in picks])
        except (ValueError, IndexError):
            raise block.fail("file", f"'{path}' line {number}: expected numbers in every "
                                     f"column, got {row}") from None
    return times, values


class Table(Block):
    """A signal from a table of time and values (inline or a CSV file)."""

    type_name = "table"
    doc = ("A signal of time from a table (`time`/`values`, or `file:` a CSV with a header, "
           "first column time): linear, previous or nearest. Output `y` (one per column).")
    equations = ("y(t) = values interpolated at t: linear between rows, or the previous row's "
                 "(zero-order hold), or the nearest row's; before the first and after the "
                 "last time: held (extrapolation hold) or the end segment continued (linear, "
                 "interpolation linear only)")
    events = ("previous and nearest: each switch (a row's time, or half-way between rows) is "
              "a time event; linear has none (kinks only, on every engine).")
    example = {"time": [0.0, 1.0, 2.0], "values": [[0.0], [1.0], [0.5]],
               "interpolation": "previous"}
    path_parameters = ("file",)

    def __new__(cls, name: str = "", **values):
        """previous and nearest interpolation switch: a table with time events."""
        if cls is Table and values.get("interpolation", "linear") != "linear":
            cls = HeldTable
        return super().__new__(cls)

    params = (Param("time", "vector", default=None, unit="s",
                    doc="the rows' times, increasing"),
              Param("values", "any", default=None,
                    doc="one row per time: a number, or a list per row for several columns"),
              Param("file", "str", default=None, structural=True,
                    doc="a CSV file (relative to the YAML) instead of time/values"),
              Param("columns", "any", default=None, structural=True,
                    doc="the CSV columns to output, by header name (default: all)"),
              Param("interpolation", "str", default="linear",
                    choices=("linear", "previous", "nearest"), structural=True,
                    doc="between rows"),
              Param("extrapolation", "str", default="hold", choices=("hold", "linear"),
                    structural=True, doc="before the first and after the last row"))

    def configure(self) -> None:
        p = self.p
        if (p.file is None) == (p.time is None):
            raise self.fail("time", "and values, or file, are needed (one of them)")
        if p.file is not None:
            times, rows = _read_csv(self, p.file, p.columns)
        else:
            if not isinstance(p.values, list) or len(p.values) != len(p.time):
                raise self.fail("values", f"must have one row per time ({len(p.time)})")
            rows = [r if isinstance(r, list) else [r] for r in p.values]
            times = list(p.time)
            if any(isinstance(v, bool) or not isinstance(v, (int, float)) for r in rows for v in r) \
                    or len({len(r) for r in rows}) != 1:
                raise self.fail("values", "must be numbers, the same count in every row")
        if any(b <= a for a, b in zip(times, times[1:])):
            raise self.fail("file" if p.file else "time", "times must be strictly increasing")
        if p.extrapolation == "linear" and p.interpolation != "linear":
            raise self.fail("extrapolation", "linear goes with interpolation: linear")
        self.times, self.rows = [float(t) for t in times], [[float(v) for v in r] for r in rows]
        self.columns = [[r[j] for r in self.rows] for j in range(len(self.rows[0]))]
        self.add_output("y", len(self.columns), depends_on=[])
        if p.interpolation != "linear":
            self.switches = (self.times[1:] if p.interpolation == "previous" else
                             [(a + b) / 2.0 for a, b in zip(self.times, self.times[1:])])
            start = self.held_index(0.0)
            self.initial_discrete_state = list(self.rows[start]) + [float(start)]

    def outputs(self, m, t, x, u):
        if len(self.times) == 1:
            return [list(self.rows[0])]
        mode = "clip" if self.p.extrapolation == "hold" else "linear"
        return [[interpolate(m, t, self.times, column, mode) for column in self.columns]]


class HeldTable(Table):
    """A table with previous or nearest interpolation: its switches are time events and
    its discrete state is the row it holds and that row's index k (``Table`` builds one
    of these for them). Each switch is one time event, in order: on_event moves to row
    k + 1, read from the rows by a traced lookup on k (so that it traces)."""

    def held_index(self, t: float) -> int:
        """The index of the row that previous/nearest interpolation gives from t on."""
        return bisect.bisect_right(self.switches, t + 1e-12 * max(1.0, abs(t)))

    def held(self, t: float) -> list[float]:
        """The row that previous/nearest interpolation gives from t on."""
        return list(self.rows[self.held_index(t)])

    def outputs(self, m, t, x, u, d):
        return [list(d[:len(self.columns)])]

    def next_time_event(self, t):
        k = bisect.bisect_right(self.switches, t)
        return self.switches[k] if k < len(self.switches) else None

    def on_event(self, m, t, x, u, d, event):
        if event != TIME_EVENT:
            return None
        k = m.min(d[-1] + 1.0, float(len(self.rows) - 1))
        return Reset(d=[row_at(m, k, column, 0, len(column)) for column in self.columns]
                    + [k])


def row_at(m, k, column: list[float], first: int, end: int):
    """column[k] for an integer-valued k in [first, end), as a balanced tree of m.where
    (exact values, depth log2 of the rows)."""
    if end - first == 1:
        return column[first]
    middle = (first + end) // 2
    return m.where(k - (middle - 0.5), row_at(m, k, column, middle, end),
                   row_at(m, k, column, first, middle))


def normal_sample(seed: int, k: int) -> float:
    """Sample k of the standard normal sequence of ``seed``: the math namespace's
    counter-based ``normal`` (SplitMix64 and Box-Muller, cosim.core.mathops), so the same
    numbers for the same seed on every run and every engine, C included, bit for bit."""
    return FLOAT_MATH.normal(float(seed), float(k))


class WhiteNoise(Block):
    """Normal samples of the given mean and variance, held for sample_time.

    Sample k of element i is ``m.normal(seed + i, k)`` (a counter-based generator: a
    hash of (seed, k), no hidden generator state), with k kept in the discrete state, so
    the update traces and every engine (interpreted, generated, FMUs in C) draws the
    same numbers bit for bit."""

    type_name = "white_noise"
    doc = ("Band-limited white noise: normal samples (`mean`, `variance`) held for "
           "`sample_time`, the same for the same `seed`. Output `y`.")
    equations = ("y(t) = mean + sqrt(variance) n_k for t_k <= t < t_k+1, t_k = sample_offset "
                 "+ k sample_time, n_k the k-th standard normal sample of seed (element i "
                 "uses seed + i)")
    events = ("A discrete block: a new sample at each instant t_k (the update). n_k = "
              "normal(seed + i, k), the math namespace's counter-based generator: key = "
              "SplitMix64(seed), a, b = outputs 2k, 2k+1 of SplitMix64 from key, u1 = "
              "(a >> 11 + 1) 2^-53, u2 = (b >> 11) 2^-53, n = sqrt(-2 ln u1) cos(2 pi u2) "
              "(Box-Muller): the same numbers on every engine and in exported FMUs, bit "
              "for bit.")
    example = {"variance": 0.01, "seed": 1, "sample_time": 0.01}
    params = (Param("variance", "vector", default=[1.0], minimum=0.0,
                    doc="variance of each sample (unit of y squared)"),
              Param("mean", "vector", default=[0.0], doc="mean (unit of y)"),
              Param("seed", "int", default=0, structural=True, doc="the sequence's seed"),
              Param("sample_time", "float", minimum=0.0, exclusive_minimum=True, unit="s",
                    structural=True, doc="how long each sample is held"),
              Param("sample_offset", "float", default=0.0, minimum=0.0, unit="s",
                    structural=True, doc="the first sample's time"),
              Param("size", "int", default=None, minimum=1, structural=True,
                    doc="number of elements (default: the longer of variance, mean)"))

    def configure(self) -> None:
        p = self.p
        n = p.size or max(len(p.variance), len(p.mean))
        if abs(p.seed) + n > 2 ** 53:
            raise self.fail("seed", f"must be below 2^53 in magnitude (exact as a double), "
                                    f"got {p.seed}")
        self.vector("variance", n)
        self.vector("mean", n)
        self.size = n
        self.add_output("y", n, depends_on=[])
        self.sample_time, self.sample_offset = p.sample_time, p.sample_offset
        self.initial_discrete_state = self.sample(FLOAT_MATH, 0.0) + [0.0]

    def sample(self, m, k) -> list:
        """The block's values at sample k (a float, or a traced expression)."""
        p = self.p
        return [mean + m.sqrt(var) * m.normal(float(p.seed + i), k)
                for i, (mean, var) in enumerate(zip(p.mean, p.variance))]

    def outputs(self, m, t, x, u, d):
        return [list(d[:self.size])]

    def update(self, m, t, x, u, d):
        k = d[-1] + 1.0
        return self.sample(m, k) + [k]
