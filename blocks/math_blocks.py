"""Static blocks (no state): gain, sum, polynomial, mux, demux, product, function, min_max,
selector, expression."""
from __future__ import annotations

from cosim.core.block import Block, Param


class Gain(Block):
    """y = k * u elementwise (a single k is applied to every element), or y = K u."""

    type_name = "gain"
    doc = "Gain: elementwise y = k u, or matrix y = K u. Input `u`, output `y`."
    equations = "y_i = k_i u_i (vector k), or y = K u (matrix K: rows = outputs)"
    example = {"K": [[1.0, 2.0], [0.0, -1.0]]}
    params = (Param("k", "vector", default=None, doc="gain per element"),
              Param("K", "matrix", default=None, doc="gain matrix (one row per output)"),
              Param("size", "int", default=None, minimum=1, structural=True,
                    doc="number of elements (default: length of k)"))

    def configure(self) -> None:
        p = self.p
        if (p.k is None) == (p.K is None):
            raise self.fail("k", "or K is needed (one of them, not both)")
        if p.K is not None:
            rows, columns = len(p.K), len(p.K[0]) if p.K else 0
            if not rows or not columns:
                raise self.fail("K", "must have at least one row and one column")
            if p.size is not None and p.size != columns:
                raise self.fail("size", f"must be the number of columns of K ({columns}), "
                                        f"got {p.size}")
            self.add_input("u", columns)
            self.add_output("y", rows, depends_on=["u"])
            return
        n = p.size or len(p.k)
        self.vector("k", n)
        self.add_input("u", n)
        self.add_output("y", n, depends_on=["u"])

    def outputs(self, m, t, x, u):
        if self.p.K is not None:
            return [[_dot(row, u[0]) for row in self.p.K]]
        return [[k * v for k, v in zip(self.p.k, u[0])]]


def _dot(row, vector) -> object:
    """sum_j row_j vector_j, left to right (the first product starts the sum)."""
    total = None
    for a, b in zip(row, vector):
        total = a * b if total is None else total + a * b
    return total


class Sum(Block):
    """y = sum_i sign_i u_i over input ports u1, u2, ... of equal size."""

    type_name = "sum"
    doc = "Signed sum of inputs `u1`, `u2`, ... (signs like \"++-\"). Output `y`."
    equations = "y = s1 u1 + s2 u2 + ..., s_i = +1 or -1 from signs"
    example = {"signs": "+-", "size": 1}
    params = (Param("signs", "str", default="++", structural=True,
                    doc="one + or - per input port"),
              Param("size", "int", minimum=1, structural=True, doc="elements per port"))

    def configure(self) -> None:
        if not self.p.signs or set(self.p.signs) - {"+", "-"}:
            raise self.fail("signs", f"must be a string of + and -, got {self.p.signs!r}")
        self.weights = [1.0 if s == "+" else -1.0 for s in self.p.signs]
        names = [f"u{i + 1}" for i in range(len(self.weights))]
        for name in names:
            self.add_input(name, self.p.size)
        self.add_output("y", self.p.size, depends_on=names)

    def outputs(self, m, t, x, u):
        total = [0.0] * self.p.size
        for weight, vector in zip(self.weights, u):
            if weight > 0:
                total = [a + b for a, b in zip(total, vector)]
            else:
                total = [a - b for a, b in zip(total, vector)]
        return [total]


class Polynomial(Block):
    """y = c0 + c1 u + c2 u^2 + ... elementwise (Horner's scheme): a static nonlinearity."""

    type_name = "polynomial"
    doc = ("Static polynomial y = c0 + c1 u + c2 u^2 + ..., elementwise. Input `u`, "
           "output `y`.")
    equations = "y = c0 + c1 u + c2 u^2 + ... (Horner's scheme), element-wise"
    example = {"coefficients": [1.0, 0.0, -0.5]}
    params = (Param("coefficients", "vector", structural=True,
                    doc="c0, c1, c2, ...: the constant term first"),
              Param("size", "int", default=1, minimum=1, structural=True,
                    doc="number of elements"))

    def configure(self) -> None:
        self.add_input("u", self.p.size)
        self.add_output("y", self.p.size, depends_on=["u"])

    def outputs(self, m, t, x, u):
        result = []
        for v in u[0]:
            total = 0.0
            for c in reversed(self.p.coefficients):
                total = total * v + c
            result.append(total)
        return [result]


def _port_sizes(block: Block) -> list[int]:
    """The ``sizes`` parameter of a mux or demux as whole numbers >= 1."""
    sizes = [int(s) for s in block.p.sizes]
    if any(s < 1 or s != f for s, f in zip(sizes, block.p.sizes)):
        raise block.fail("sizes", "must be whole numbers >= 1")
    return sizes


class Mux(Block):
    """Concatenate inputs u1, u2, ... of the given sizes into y."""

    type_name = "mux"
    doc = "Concatenate inputs `u1`, `u2`, ... (sizes given) into output `y`."
    equations = "y = (u1, u2, ...) concatenated"
    example = {"sizes": [1, 2]}
    params = (Param("sizes", "vector", structural=True, doc="size of each input port"),)

    def configure(self) -> None:
        sizes = _port_sizes(self)
        names = [f"u{i + 1}" for i in range(len(sizes))]
        for name, size in zip(names, sizes):
            self.add_input(name, size)
        self.add_output("y", sum(sizes), depends_on=names)

    def outputs(self, m, t, x, u):
        return [[v for vector in u for v in vector]]


class Demux(Block):
    """Split u into outputs y1, y2, ... of the given sizes."""

    type_name = "demux"
    doc = "Split input `u` into outputs `y1`, `y2`, ... of the given sizes."
    equations = "(y1, y2, ...) = u split in order"
    example = {"sizes": [2, 1]}
    params = (Param("sizes", "vector", structural=True, doc="size of each output port"),)

    def configure(self) -> None:
        sizes = _port_sizes(self)
        self.bounds = []
        start = 0
        self.add_input("u", sum(sizes))
        for i, size in enumerate(sizes):
            self.add_output(f"y{i + 1}", size, depends_on=["u"])
            self.bounds.append((start, start + size))
            start += size

    def outputs(self, m, t, x, u):
        return [list(u[0][a:b]) for a, b in self.bounds]


class Selector(Block):
    """y = (u[i] for i in indices), indices counted from 0 as in signal names."""

    type_name = "selector"
    doc = "Pick elements of `u` by index (from 0, as in `u[0]`): y_j = u[indices_j]. Output `y`."
    equations = "y_j = u_(indices_j), indices from 0 (a signal's u[0] is its first element)"
    example = {"indices": [2, 0], "size": 3}
    params = (Param("indices", "vector", structural=True,
                    doc="the elements of u to output, in order (repeats allowed)"),
              Param("size", "int", default=None, minimum=1, structural=True,
                    doc="elements of u (default: the largest index + 1)"))

    def configure(self) -> None:
        indices = [int(i) for i in self.p.indices]
        if any(i < 0 or i != v for i, v in zip(indices, self.p.indices)):
            raise self.fail("indices", "must be whole numbers >= 0")
        size = self.p.size or max(indices) + 1
        if max(indices) >= size:
            raise self.fail("indices", f"must be < size {size}, got {max(indices)}")
        self.selected = indices
        self.add_input("u", size)
        self.add_output("y", len(indices), depends_on=["u"])

    def outputs(self, m, t, x, u):
        return [[u[0][i] for i in self.selected]]
