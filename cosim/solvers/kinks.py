"""Which kinks of a diagram's equations a run actually crossed: the error estimate's order.

RK4 loses its order where the right-hand side is not smooth: at the point where an
``abs``, ``min``/``max``, ``sat``, ``clip``, ``sgn``, ``where`` or ``floor``/``ceil``/
``round`` of a traced equation changes branch. A diagram that uses one but never crosses
it (``abs(x + 10)`` with ``|x| < 1``) is as smooth as one without it, and keeps order 4.

After the run, each kink's switching quantity (its argument for ``abs``/``sgn``, ``a - b``
for ``min``/``max``, ``x -+ 1`` for ``sat``, ``x - lo`` and ``x - hi`` for ``clip``, the
condition for ``where``, the whole value for ``floor``/``ceil``/``round``) is evaluated
with numpy at every recorded row, from the recorded signals: time, the block's inputs
(the outputs feeding them) and its states where an output is a state as it is. A kink
counts if the quantity takes both signs over the run (a new whole value for the
rounding functions, a new branch for ``where``/``sgn``), or if it cannot be evaluated
(an input or state not recorded, a hybrid block's discrete state): the former structural
rule, on the safe side.

What it cannot see: a crossing and its return between two recorded rows (with
``record_every`` > 1 the rows are sparser than the steps).
"""
from __future__ import annotations

from typing import Any, Callable

import numpy as np

from cosim.core.diagram import Wiring
from cosim.core.mathops import MATH_BY_NAME
from cosim.output.results import Results

#: the math functions whose derivative jumps somewhere (``cosim.core.mathops``)
KINKED_FUNCTIONS = frozenset({"abs", "min", "max", "sat", "sgn", "where", "clip", "floor",
                              "ceil", "round"})

_ARITHMETIC: dict[str, Callable[..., Any]] = {
    "add": np.add, "sub": np.subtract, "mul": np.multiply, "div": np.divide,
    "pow": np.power, "neg": np.negative}
#: numpy versions of the namespace's functions (each the same function on arrays); the
#: others are the float implementation, vectorised
_NUMPY: dict[str, Callable[..., Any]] = {
    "sin": np.sin, "cos": np.cos, "tan": np.tan, "exp": np.exp, "log": np.log,
    "sqrt": np.sqrt, "log10": np.log10, "sinh": np.sinh, "cosh": np.cosh, "tanh": np.tanh,
    "floor": np.floor, "ceil": np.ceil, "atan2": np.arctan2, "asin": np.arcsin,
    "acos": np.arccos, "atan": np.arctan, "abs": np.abs, "sgn": np.sign,
    "min": lambda a, b: np.where(b < a, b, a), "max": lambda a, b: np.where(b > a, b, a),
    "sat": lambda x: np.clip(x, -1.0, 1.0),
    "where": lambda c, a, b: np.where(c > 0.0, a, b),
    "clip": lambda x, lo, hi: np.where(x < lo, lo, np.where(x > hi, hi, x))}


class _Unknown(Exception):
    """A symbol whose values over the run are not in the results."""


def kinks_crossed(wiring: Wiring, results: Results) -> list[str]:
    """The kinks of the traced equations that the run crossed, or that cannot be checked
    from its recorded signals, each as ``block: function`` (module docstring); blocks that
    do not trace (FMUs) are taken as smooth."""
    from cosim.codegen.contract import trace_blocks
    from cosim.codegen.symbolic import nodes_in_order
    crossed = []
    for i, traced in enumerate(trace_blocks(wiring)):
        if isinstance(traced, str):
            continue
        roots = [e for port in traced.outputs for e in port] + list(traced.derivatives)
        kinks = [node for node in nodes_in_order(roots) if node.op in KINKED_FUNCTIONS]
        if not kinks:
            continue
        values = _Values(wiring, i, traced, results)
        for node in kinks:
            try:
                switched = _switched(node, values)
            except _Unknown:
                switched = True
            if switched:
                crossed.append(f"{wiring.names[i]}: {node.op}")
                break                        # one per block says enough
    return crossed


def _switched(node, values: _Values) -> bool:
    """Whether the kink ``node`` changed branch between the recorded rows."""
    args = [values(a) for a in node.args]
    if node.op == "abs":
        return _both_signs(args[0])
    if node.op in ("min", "max"):
        return _both_signs(args[0] - args[1])
    if node.op == "sat":
        return _both_signs(args[0] - 1.0) or _both_signs(args[0] + 1.0)
    if node.op == "clip":
        return _both_signs(args[0] - args[1]) or _both_signs(args[0] - args[2])
    if node.op == "where":
        return _changes(args[0] > 0.0)
    if node.op == "sgn":
        return _changes(np.sign(args[0]))
    return _changes(values(node))                # floor, ceil, round: a new whole value


def _both_signs(quantity: np.ndarray) -> bool:
    quantity = np.asarray(quantity, dtype=float)
    return bool(np.any(quantity > 0.0) and np.any(quantity < 0.0)) or \
        bool(np.any(np.isnan(quantity)))


def _changes(values: np.ndarray) -> bool:
    values = np.atleast_1d(np.asarray(values, dtype=float))
    return bool(np.any(values != values[0])) or bool(np.any(np.isnan(values)))


class _Values:
    """Each expression of one traced block over the recorded rows (memoised)."""

    def __init__(self, wiring: Wiring, i: int, traced, results: Results) -> None:
        self.wiring, self.i, self.results = wiring, i, results
        self.rows = len(results.time)
        self.memo: dict[int, tuple[Any, np.ndarray]] = {}
        self.states = {}                         # state index -> (port, element)
        for port, exprs in enumerate(traced.outputs):
            for element, e in enumerate(exprs):
                if e.op == "sym" and e.value.kind == "state":
                    self.states.setdefault(e.value.index[0], (port, element))

    def __call__(self, e) -> np.ndarray:
        entry = self.memo.get(id(e))
        if entry is not None:
            return entry[1]
        if e.op == "const":
            value = np.full(self.rows, float(e.value))
        elif e.op == "sym":
            value = self._symbol(e.value)
        else:
            args = [self(a) for a in e.args]
            function = _ARITHMETIC.get(e.op) or _NUMPY.get(e.op) or \
                np.vectorize(MATH_BY_NAME[e.op].evaluate, otypes=[float])
            with np.errstate(all="ignore"):
                value = np.asarray(function(*args), dtype=float)
        self.memo[id(e)] = e, value
        return value

    def _symbol(self, symbol) -> np.ndarray:
        if symbol.kind == "time":
            return np.asarray(self.results.time, dtype=float)
        if symbol.kind == "input":
            port, element = symbol.index
            source = self.wiring.sources[self.i][port]
            if source is None:
                raise _Unknown()
            size = self.wiring.blocks[source.block].output_ports[source.port].size
            column = range(size)[source.elements][element]
            return self._output(source.block, source.port, column)
        if symbol.kind == "state" and symbol.index[0] in self.states:
            return self._output(self.i, *self.states[symbol.index[0]])
        raise _Unknown()

    def _output(self, block: int, port: int, element: int) -> np.ndarray:
        name = f"{self.wiring.names[block]}.{self.wiring.blocks[block].output_ports[port].name}"
        if name not in self.results.signals:
            raise _Unknown()
        table = np.asarray(self.results.signals[name], dtype=float)
        return table.reshape(len(table), -1)[:, element]
