"""Lookup tables (category nonlinear): lookup_table (1-D) and lookup_table_2d, linear
interpolation between breakpoints, written with ``m.where`` so that they trace (every
engine, C export). Linear interpolation is continuous in the input: no switch, no event.
"""
from __future__ import annotations

from cosim.core.block import Block, Param

EXTRAPOLATIONS = ("clip", "linear")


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
    """y = table(u), element-wise, linear between breakpoints."""

    type_name = "lookup_table"
    doc = ("1-D lookup table: y = values interpolated linearly at u between breakpoints. "
           "Input `u`, output `y`.")
    equations = ("y = v_k + (v_k+1 - v_k) (u - b_k) / (b_k+1 - b_k) for b_k <= u <= b_k+1; "
                 "outside [b_0, b_n]: v_0 or v_n (extrapolation clip) or the end segment "
                 "continued (linear)")
    events = "Linear interpolation is continuous: no switch."
    example = {"breakpoints": [0.0, 1.0, 2.0], "values": [0.0, 1.0, 4.0]}
    params = (Param("breakpoints", "vector", doc="b_0 < b_1 < ... (unit of u)"),
              Param("values", "vector", doc="y at each breakpoint (unit of y)"),
              Param("interpolation", "str", default="linear", choices=("linear",),
                    structural=True, doc="linear (nearest and previous switch: events)"),
              Param("extrapolation", "str", default="clip", choices=EXTRAPOLATIONS,
                    structural=True, doc="outside the breakpoints: clip or linear"),
              Param("size", "int", default=1, minimum=1, structural=True,
                    doc="elements of u (the same table for each)"))

    def configure(self) -> None:
        n = len(_increasing(self, "breakpoints"))
        if len(self.p.values) != n:
            raise self.fail("values", f"must have one value per breakpoint ({n}), got "
                                      f"{len(self.p.values)}")
        self.add_input("u", self.p.size)
        self.add_output("y", self.p.size, depends_on=["u"])

    def outputs(self, m, t, x, u):
        p = self.p
        return [[interpolate(m, v, p.breakpoints, p.values, p.extrapolation) for v in u[0]]]


class LookupTable2D(Block):
    """y = table(u1, u2), bilinear between breakpoints."""

    type_name = "lookup_table_2d"
    doc = ("2-D lookup table, bilinear: rows by `u1`, columns by `u2`. Inputs `u1`, `u2`, "
           "output `y`.")
    equations = ("y = bilinear interpolation of table[i][j] (row i at row_breakpoints_i, "
                 "column j at column_breakpoints_j) at (u1, u2): first along u1 in each "
                 "column, then along u2; extrapolation as lookup_table, in each direction")
    events = "Bilinear interpolation is continuous: no switch."
    example = {"row_breakpoints": [0.0, 1.0], "column_breakpoints": [0.0, 1.0, 2.0],
               "table": [[0.0, 1.0, 2.0], [1.0, 2.0, 4.0]]}
    params = (Param("row_breakpoints", "vector", doc="breakpoints of u1 (rows)"),
              Param("column_breakpoints", "vector", doc="breakpoints of u2 (columns)"),
              Param("table", "matrix", doc="y at each (row, column) breakpoint"),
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
        self.add_input("u1", self.p.size)
        self.add_input("u2", self.p.size)
        self.add_output("y", self.p.size, depends_on=["u1", "u2"])

    def outputs(self, m, t, x, u):
        p = self.p
        result = []
        for a, b in zip(u[0], u[1]):
            along_rows = [interpolate(m, a, p.row_breakpoints, [row[j] for row in p.table],
                                      p.extrapolation)
                          for j in range(len(p.column_breakpoints))]
            result.append(interpolate(m, b, p.column_breakpoints, along_rows,
                                      p.extrapolation))
        return [result]
