"""Generic wiring blocks: gain, sum, polynomial, mux, demux."""
from __future__ import annotations

from cosim.core.block import Block, Param


class Gain(Block):
    """y = k * u, elementwise (a single k is applied to every element)."""

    type_name = "gain"
    doc = "Elementwise gain y = k u. Input `u`, output `y`."
    params = (Param("k", "vector", doc="gain per element"),
              Param("size", "int", default=None, minimum=1, structural=True,
                    doc="number of elements (default: length of k)"))

    def configure(self) -> None:
        n = self.p.size or len(self.p.k)
        self.vector("k", n)
        self.add_input("u", n)
        self.add_output("y", n, depends_on=["u"])

    def outputs(self, m, t, x, u):
        return [[k * v for k, v in zip(self.p.k, u[0])]]


class Sum(Block):
    """y = sum_i sign_i u_i over input ports u1, u2, ... of equal size."""

    type_name = "sum"
    doc = "Signed sum of inputs `u1`, `u2`, ... (signs like \"++-\"). Output `y`."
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
