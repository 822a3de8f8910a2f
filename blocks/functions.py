"""Static nonlinear maps of the math category: product, function, min_max, expression.

Element-wise on vectors; every input of a block has the block's ``size``. All of them
trace (no branch on a signal value), so they run on every engine and export to C.
"""
from __future__ import annotations

from cosim.core.block import Block, Param

from blocks.expression_parser import ExpressionError, evaluate, parse_expression

_SIZE = Param("size", "int", default=1, minimum=1, structural=True,
              doc="elements per port")


class Product(Block):
    """y = u1 op2 u2 op3 u3 ..., each op * or /; a leading / divides 1 by u1."""

    type_name = "product"
    doc = "Multiply or divide inputs `u1`, `u2`, ... element-wise (ops like \"*/\"). Output `y`."
    equations = ("y = 1 (op1 u1) (op2 u2) ..., each op * (multiply) or / (divide), "
                 "element-wise, left to right")
    example = {"ops": "**/", "size": 1}
    params = (Param("ops", "str", default="**", structural=True,
                    doc="one * or / per input port"), _SIZE)

    def configure(self) -> None:
        ops = self.p.ops
        if not isinstance(ops, str) or not ops or set(ops) - {"*", "/"}:
            raise self.fail("ops", f"must be a string of * and /, got {ops!r}")
        names = [f"u{i + 1}" for i in range(len(ops))]
        for name in names:
            self.add_input(name, self.p.size)
        self.add_output("y", self.p.size, depends_on=names)

    def outputs(self, m, t, x, u):
        result = []
        for i in range(self.p.size):
            value = None
            for op, vector in zip(self.p.ops, u):
                if value is None:
                    value = vector[i] if op == "*" else 1.0 / vector[i]
                else:
                    value = value * vector[i] if op == "*" else value / vector[i]
            result.append(value)
        return [result]


def _function_table(m) -> dict:
    """The functions of the ``function`` block on the namespace ``m``."""
    return {
        "abs": m.abs, "sign": m.sgn, "sqrt": m.sqrt, "exp": m.exp, "log": m.log,
        "log10": m.log10, "square": lambda v: v * v, "reciprocal": lambda v: 1.0 / v,
        "sin": m.sin, "cos": m.cos, "tan": m.tan, "asin": m.asin, "acos": m.acos,
        "atan": m.atan, "sinh": m.sinh, "cosh": m.cosh, "tanh": m.tanh, "floor": m.floor,
        "ceil": m.ceil, "round": m.round,
    }


FUNCTIONS = ("abs", "sign", "sqrt", "exp", "log", "log10", "square", "reciprocal", "sin",
             "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "floor", "ceil",
             "round")


class Function(Block):
    """y = f(u) element-wise, f one of FUNCTIONS."""

    type_name = "function"
    doc = "A function of the input, element-wise: y = f(u) (abs, sign, sqrt, exp, ...). " \
          "Input `u`, output `y`."
    equations = ("y_i = f(u_i); sign is 1, -1 or 0; square u^2; reciprocal 1/u; round "
                 "half away from zero; angles in rad")
    example = {"function": "sqrt", "size": 1}
    params = (Param("function", "str", choices=FUNCTIONS, structural=True,
                    doc="the function applied"), _SIZE)

    def configure(self) -> None:
        self.add_input("u", self.p.size)
        self.add_output("y", self.p.size, depends_on=["u"])

    def outputs(self, m, t, x, u):
        f = _function_table(m)[self.p.function]
        return [[f(v) for v in u[0]]]


class MinMax(Block):
    """The smallest or largest: over the elements of one input, or element-wise over
    several inputs."""

    type_name = "min_max"
    doc = ("Minimum or maximum: of the elements of `u1` (one input; `y` has one element) "
           "or element-wise over `u1`..`un`. Output `y`.")
    equations = ("inputs = 1: y = min_j u1_j (or max); inputs = n > 1: y_i = min(u1_i, ..., "
                 "un_i) (or max)")
    example = {"mode": "max", "inputs": 2, "size": 1}
    params = (Param("mode", "str", default="min", choices=("min", "max"), structural=True,
                    doc="min or max"),
              Param("inputs", "int", default=1, minimum=1, structural=True,
                    doc="number of input ports"),
              _SIZE)

    def configure(self) -> None:
        names = [f"u{i + 1}" for i in range(self.p.inputs)]
        for name in names:
            self.add_input(name, self.p.size)
        self.add_output("y", 1 if self.p.inputs == 1 else self.p.size, depends_on=names)

    def outputs(self, m, t, x, u):
        pick = m.min if self.p.mode == "min" else m.max
        if self.p.inputs == 1:
            value = u[0][0]
            for v in u[0][1:]:
                value = pick(value, v)
            return [[value]]
        result = []
        for i in range(self.p.size):
            value = u[0][i]
            for vector in u[1:]:
                value = pick(value, vector[i])
            result.append(value)
        return [result]


class Expression(Block):
    """y = f(t, inputs, parameters), a formula in a string, parsed safely (never eval)."""

    type_name = "expression"
    doc = ("A formula of the inputs, t and parameters, e.g. \"k*u1*sin(u2) - t\", parsed "
           "safely onto the math namespace. Inputs as named, output `y`.")
    equations = ("y_i = expression(t, u1_i, u2_i, ..., parameters), element-wise; the "
                 "functions of the math namespace (docs/blocks.md section 4), + - * / **, "
                 "constants pi and e")
    example = {"expression": "k*u1*sin(u2) - t", "inputs": ["u1", "u2"],
               "parameters": {"k": 2.0}}
    params = (Param("expression", "str", structural=True, doc="the formula"),
              Param("inputs", "any", default=["u"], structural=True,
                    doc="names of the input ports (each of `size` elements)"),
              Param("parameters", "any", default=None, structural=True,
                    doc="named numbers the formula may use (folded in at export)"),
              _SIZE)

    def configure(self) -> None:
        p = self.p
        inputs = p.inputs if isinstance(p.inputs, list) else None
        if not inputs or not all(isinstance(n, str) and n.isidentifier() for n in inputs) \
                or len(set(inputs)) != len(inputs):
            raise self.fail("inputs", f"must be a list of distinct names, got {p.inputs!r}")
        values = p.parameters if p.parameters is not None else {}
        if not isinstance(values, dict) or not all(
                isinstance(k, str) and k.isidentifier() and isinstance(v, (int, float))
                and not isinstance(v, bool) for k, v in values.items()):
            raise self.fail("parameters", f"must map names to numbers, got {values!r}")
        clash = sorted(set(inputs) & set(values) | ({"t", "y"} & set(inputs))
                       | ({"t"} & set(values)))
        if clash:
            raise self.fail("inputs", f"name(s) {', '.join(clash)} used twice (inputs, "
                                      f"parameters, t and the output y must differ)")
        try:
            self.tree = parse_expression(p.expression, set(inputs) | set(values))
        except ExpressionError as error:
            raise self.fail("expression", f"{p.expression!r}: {error}") from None
        self.constants = {k: float(v) for k, v in values.items()}
        for name in inputs:
            self.add_input(name, p.size)
        self.add_output("y", p.size, depends_on=inputs)

    def outputs(self, m, t, x, u):
        result = []
        for i in range(self.p.size):
            values = dict(self.constants, t=t)
            values.update({name: vector[i] for name, vector in zip(self.p.inputs, u)})
            result.append(evaluate(self.tree, m, values) + 0.0)
        return [result]
