"""Lookup tables (category nonlinear): lookup_table (1-D) and lookup_table_2d, written with
``m.where`` so that they trace (every engine, C export).

``interpolation: linear`` is continuous in the input: no switch, no event. ``previous``
and ``nearest`` are piecewise constant: the output jumps where the input crosses a
switch value (a breakpoint for previous, the midpoint of two breakpoints for nearest),
and each switch value is a zero crossing (``u - s``, either direction), so the master
lands its step on it, as for ``quantizer`` (and ``table``'s switches in time are time
events). As for the other blocks whose output is written on the input at the instant
(blocks/nonlinear.py's docstring), the step that ends just after a located switch keeps
an O(h) error J (t_s - t_k) / 6 of the integral (J the jump). At a switch value itself
the output is the upper side's (previous: a breakpoint's own value; nearest: half-way
rounds up, as ``table`` and scipy's ``interp1d(kind="nearest-up")``).
"""
from __future__ import annotations

from cosim.core.block import Block, Param

EXTRAPOLATIONS = ("clip", "linear")
INTERPOLATIONS = ("linear", "nearest", "previous")


def switch_values(breakpoints: list[float], interpolation: str) -> list[float]:
    """Where a piecewise-constant table's output jumps: the breakpoints after the first
    (previous) or the midpoints between breakpoints (nearest)."""
    if interpolation == "previous":
        return list(breakpoints[1:])
    return [(a + b) / 2.0 for a, b in zip(breakpoints, breakpoints[1:])]


def held_value(m, u, switches: list[float], values: list[float]):
    """values[k] for switches[k-1] <= u < switches[k] (values[0] below the first switch,
    values[-1] from the last on): a chain of ``m.where`` (traces). The end values also
    serve outside the breakpoints (extrapolation clip)."""
    result = values[0]
    for s, v in zip(switches, values[1:]):
        result = m.where(s - u, result, v)      # below s: what it was; from s on: v
    return result


def lookup(m, u, breakpoints, values, interpolation: str, extrapolation: str):
    """The 1-D table at u, by its interpolation (linear, previous or nearest)."""
    if interpolation == "linear":
        return interpolate(m, u, breakpoints, values, extrapolation)
    return held_value(m, u, switch_values(breakpoints, interpolation), values)


def _check_interpolation(block: Block) -> None:
    if block.p.extrapolation == "linear" and block.p.interpolation != "linear":
        raise block.fail("extrapolation", "linear goes with interpolation: linear")


def _increasing(block: Block, name: str, minimum: int = 2) -> list[float]:
    values = getattr(block.p, name)
    if len(values) < minimum:
        raise block.fail(name, f"must have at least {minimum} values, got {len(values)}")
    if any(b <= a for a, b in zip(values, values[1:])):
        raise block.fail(name, "must be strictly increasing")
    return values


def interpolate(m, u, breakpoints, values, extrapolation: str):
    """Piecewise-linear interpolation of (breakpoints, values) at u; outside the range the
    end value (clip) or the end segment continued (linear). The segment is chosen with
    ``m.where`` (segment k for u > b_k), each segment's line written as numpy.interp
    writes it: v_k + (v_k+1 - v_k) / (b_k+1 - b_k) (u - b_k)."""
    if extrapolation == "clip":
        u = m.clip(u, breakpoints[0], breakpoints[-1])
    result = None
    for k in range(len(breakpoints) - 1):
        b0, b1, v0, v1 = breakpoints[k], breakpoints[k + 1], values[k], values[k + 1]
        line = (v1 - v0) / (b1 - b0) * (u - b0) + v0
        result = line if result is None else m.where(u - b0, line, result)
    return result


class LookupTable(Block):
    """y = table(u), element-wise: linear, previous or nearest between breakpoints."""

    type_name = "lookup_table"
    doc = ("1-D lookup table: y = values at u, interpolated between breakpoints (linear, "
           "previous or nearest). Input `u`, output `y`.")
    equations = ("linear: y = v_k + (v_k+1 - v_k) (u - b_k) / (b_k+1 - b_k) for b_k <= u <= "
                 "b_k+1; previous: y = v_k for b_k <= u < b_k+1; nearest: y = v_k for "
                 "(b_k-1 + b_k)/2 <= u < (b_k + b_k+1)/2 (half-way rounds up); outside "
                 "[b_0, b_n]: v_0 or v_n (extrapolation clip) or the end segment continued "
                 "(linear, interpolation linear only)")
    events = ("linear is continuous: no switch. previous and nearest: zero crossings u - s "
              "(either direction) per element at each switch value s (the breakpoints "
              "b_1..b_n, or the midpoints), so the master lands on each jump; the step "
              "ending just after one keeps an O(h) error J (t_s - t_k)/6 (as quantizer).")
    example = {"breakpoints": [0.0, 1.0, 2.0], "values": [0.0, 1.0, 4.0]}

    def __new__(cls, name: str = "", **values):
        """previous and nearest interpolation jump: a table with zero crossings."""
        if cls is LookupTable and values.get("interpolation", "linear") != "linear":
            cls = SteppedLookupTable
        return super().__new__(cls)

    params = (Param("breakpoints", "vector", doc="b_0 < b_1 < ... (unit of u)"),
              Param("values", "vector", doc="y at each breakpoint (unit of y)"),
              Param("interpolation", "str", default="linear", choices=INTERPOLATIONS,
                    structural=True, doc="between breakpoints: linear, previous or nearest "
                                         "(these two jump: zero crossings)"),
              Param("extrapolation", "str", default="clip", choices=EXTRAPOLATIONS,
                    structural=True, doc="outside the breakpoints: clip or linear"),
              Param("size", "int", default=1, minimum=1, structural=True,
                    doc="elements of u (the same table for each)"))

    def configure(self) -> None:
        n = len(_increasing(self, "breakpoints"))
        if len(self.p.values) != n:
            raise self.fail("values", f"must have one value per breakpoint ({n}), got "
                                      f"{len(self.p.values)}")
        _check_interpolation(self)
        self.add_input("u", self.p.size)
        self.add_output("y", self.p.size, depends_on=["u"])
        self.switches = switch_values(self.p.breakpoints, self.p.interpolation)

    def outputs(self, m, t, x, u):
        p = self.p
        return [[lookup(m, v, p.breakpoints, p.values, p.interpolation, p.extrapolation)
                 for v in u[0]]]


class SteppedLookupTable(LookupTable):
    """A lookup_table with previous or nearest interpolation: each switch value is a zero
    crossing of each element (``LookupTable`` builds one of these for them)."""

    def configure(self) -> None:
        super().configure()
        for i in range(self.p.size):
            for j in range(len(self.switches)):
                self.add_zero_crossing(f"switch_{i}_{j}")

    def zero_crossings(self, m, t, x, u):
        return [v - s for v in u[0] for s in self.switches]


class LookupTable2D(Block):
    """y = table(u1, u2): bilinear, previous or nearest between breakpoints."""

    type_name = "lookup_table_2d"
    doc = ("2-D lookup table: rows by `u1`, columns by `u2` (bilinear, previous or nearest "
           "in each direction). Inputs `u1`, `u2`, output `y`.")
    equations = ("linear: y = bilinear interpolation of table[i][j] (row i at "
                 "row_breakpoints_i, column j at column_breakpoints_j) at (u1, u2): first "
                 "along u1 in each column, then along u2; previous / nearest: y = "
                 "table[i][j] with i, j chosen in each direction as lookup_table's; "
                 "extrapolation as lookup_table, in each direction")
    events = ("linear (bilinear) is continuous: no switch. previous and nearest: zero "
              "crossings u1 - s and u2 - s at each switch value of rows and columns, as "
              "lookup_table's.")
    example = {"row_breakpoints": [0.0, 1.0], "column_breakpoints": [0.0, 1.0, 2.0],
               "table": [[0.0, 1.0, 2.0], [1.0, 2.0, 4.0]]}

    def __new__(cls, name: str = "", **values):
        """previous and nearest interpolation jump: a table with zero crossings."""
        if cls is LookupTable2D and values.get("interpolation", "linear") != "linear":
            cls = SteppedLookupTable2D
        return super().__new__(cls)

    params = (Param("row_breakpoints", "vector", doc="breakpoints of u1 (rows)"),
              Param("column_breakpoints", "vector", doc="breakpoints of u2 (columns)"),
              Param("table", "matrix", doc="y at each (row, column) breakpoint"),
              Param("interpolation", "str", default="linear", choices=INTERPOLATIONS,
                    structural=True, doc="in each direction: linear, previous or nearest "
                                         "(these two jump: zero crossings)"),
              Param("extrapolation", "str", default="clip", choices=EXTRAPOLATIONS,
                    structural=True, doc="outside the breakpoints: clip or linear"),
              Param("size", "int", default=1, minimum=1, structural=True,
                    doc="elements of u1 and u2"))

    def configure(self) -> None:
        rows = len(_increasing(self, "row_breakpoints"))
        columns = len(_increasing(self, "column_breakpoints"))
        if len(self.p.table) != rows or len(self.p.table[0]) != columns:
            raise self.fail("table", f"must be {rows} rows (row_breakpoints) of {columns} "
                                     f"values (column_breakpoints), got {len(self.p.table)} "
                                     f"of {len(self.p.table[0])}")
        _check_interpolation(self)
        self.add_input("u1", self.p.size)
        self.add_input("u2", self.p.size)
        self.add_output("y", self.p.size, depends_on=["u1", "u2"])

    def outputs(self, m, t, x, u):
        p = self.p
        result = []
        for a, b in zip(u[0], u[1]):
            along_rows = [lookup(m, a, p.row_breakpoints, [row[j] for row in p.table],
                                 p.interpolation, p.extrapolation)
                          for j in range(len(p.column_breakpoints))]
            result.append(lookup(m, b, p.column_breakpoints, along_rows, p.interpolation,
                                 p.extrapolation))
        return [result]


class SteppedLookupTable2D(LookupTable2D):
    """A lookup_table_2d with previous or nearest interpolation: each switch value of the
    rows (on u1) and of the columns (on u2) is a zero crossing of each element."""

    def configure(self) -> None:
        super().configure()
        p = self.p
        self.row_switches = switch_values(p.row_breakpoints, p.interpolation)
        self.column_switches = switch_values(p.column_breakpoints, p.interpolation)
        for i in range(p.size):
            for j in range(len(self.row_switches)):
                self.add_zero_crossing(f"row_{i}_{j}")
            for j in range(len(self.column_switches)):
                self.add_zero_crossing(f"column_{i}_{j}")

    def zero_crossings(self, m, t, x, u):
        return [c for a, b in zip(u[0], u[1])
                for c in ([a - s for s in self.row_switches]
                          + [b - s for s in self.column_switches])]
