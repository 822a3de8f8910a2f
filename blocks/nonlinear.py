"""Switching blocks (category nonlinear): saturation, dead_zone, relay, quantizer, switch,
compare, logic.

Each switch is a zero crossing (declared with ``add_zero_crossing``), so the master lands
its step on it instead of stepping over it; the outputs are written with ``m.where`` and
``m.clip`` on the input at the instant (they trace), except relay's, whose hysteresis is a
mode in the discrete state that its crossings' ``on_event`` switch. Element-wise on
vectors; ``size`` follows from vector parameters. They run on the hybrid master
(docs/master.md) on the interpreted and generated engines, and export to FMUs (their
equations trace: relay's ``on_event`` sets the mode without a Python branch on d).

A limitation of the outputs written on the input at the instant (all but relay): the
step that ends just after a located switch has RK4's last stage (weight 1/6) already on
the new value, so a jump J of the output at t_s adds J (t_s - t_k) / 6 to the integral of
that one step (t_k the step's start): O(h) per switch for the discontinuous ones
(quantizer, switch, compare, logic), O(h^2) for the kinks of saturation and dead_zone.
tests/unit/blocks/test_library_hybrid.py measures it to 1e-9 on a quantized ramp. Holding
each switch's side as a mode in ``d`` (as relay does) would remove it; the modes' initial
values would have to come from the inputs at the start, which the contract does not give.
"""
from __future__ import annotations

from blocks.elementwise import SIZE_FROM_VECTORS, elements
from cosim.core.block import Block, Param, Reset

OPERATORS = ("<", "<=", ">", ">=", "==", "!=")


class Saturation(Block):
    """y = clip(u, lower, upper)."""

    type_name = "saturation"
    doc = "Saturation: y = u limited to [lower, upper]. Input `u`, output `y`."
    equations = "y = lower if u < lower, upper if u > upper, else u"
    events = "Zero crossings u - upper and u - lower (either direction) per element."
    example = {"lower": -1.0, "upper": 1.0}
    params = (Param("lower", "vector", default=[-1.0], doc="lower limit (unit of u)"),
              Param("upper", "vector", default=[1.0], doc="upper limit (unit of u)"), SIZE_FROM_VECTORS)

    def configure(self) -> None:
        n = elements(self, "lower", "upper")
        if any(lo > hi for lo, hi in zip(self.p.lower, self.p.upper)):
            raise self.fail("lower", "must not be above upper")
        self.add_input("u", n)
        self.add_output("y", n, depends_on=["u"])
        for i in range(n):
            self.add_zero_crossing(f"upper_{i}")
            self.add_zero_crossing(f"lower_{i}")

    def outputs(self, m, t, x, u):
        return [[m.clip(v, lo, hi) for v, lo, hi in zip(u[0], self.p.lower, self.p.upper)]]

    def zero_crossings(self, m, t, x, u):
        return [c for v, lo, hi in zip(u[0], self.p.lower, self.p.upper)
                for c in (v - hi, v - lo)]


class DeadZone(Block):
    """y = 0 on [start, end], u - end above, u - start below."""

    type_name = "dead_zone"
    doc = "Dead zone: y = 0 for start <= u <= end, u - end above, u - start below. Input `u`."
    equations = "y = u - end if u > end, u - start if u < start, else 0"
    events = "Zero crossings u - end and u - start (either direction) per element."
    example = {"start": -0.5, "end": 0.5}
    params = (Param("start", "vector", default=[-0.5], doc="lower end of the zone (unit of u)"),
              Param("end", "vector", default=[0.5], doc="upper end of the zone (unit of u)"),
              SIZE_FROM_VECTORS)

    def configure(self) -> None:
        n = elements(self, "start", "end")
        if any(a > b for a, b in zip(self.p.start, self.p.end)):
            raise self.fail("start", "must not be above end")
        self.add_input("u", n)
        self.add_output("y", n, depends_on=["u"])
        for i in range(n):
            self.add_zero_crossing(f"end_{i}")
            self.add_zero_crossing(f"start_{i}")

    def outputs(self, m, t, x, u):
        return [[v - m.clip(v, a, b) for v, a, b in zip(u[0], self.p.start, self.p.end)]]

    def zero_crossings(self, m, t, x, u):
        return [c for v, a, b in zip(u[0], self.p.start, self.p.end) for c in (v - b, v - a)]


class Relay(Block):
    """On/off with hysteresis: switches on when u rises to on_threshold, off when it falls
    to off_threshold; the mode is the discrete state."""

    type_name = "relay"
    doc = ("Relay with hysteresis: on (on_value) when u reaches on_threshold, off (off_value) "
           "when u falls to off_threshold. Input `u`, output `y`.")
    equations = ("mode on -> off when u falls to off_threshold, off -> on when u rises to "
                 "on_threshold (on_threshold >= off_threshold); y = on_value if on else "
                 "off_value")
    events = ("Zero crossings u - on_threshold (rising) and u - off_threshold (falling) per "
              "element; the mode (1 on, 0 off) is the discrete state.")
    example = {"on_threshold": 0.5, "off_threshold": -0.5, "on_value": 1.0, "off_value": 0.0}
    params = (Param("on_threshold", "vector", default=[0.5], doc="u at which it switches on"),
              Param("off_threshold", "vector", default=[-0.5],
                    doc="u at which it switches off"),
              Param("on_value", "vector", default=[1.0], doc="y when on"),
              Param("off_value", "vector", default=[0.0], doc="y when off"),
              Param("initial", "any", default="off", structural=True,
                    doc="the mode at the start: on or off (YAML's on/off booleans too)"),
              SIZE_FROM_VECTORS)

    def configure(self) -> None:
        n = elements(self, "on_threshold", "off_threshold", "on_value", "off_value")
        if any(off > on for on, off in zip(self.p.on_threshold, self.p.off_threshold)):
            raise self.fail("off_threshold", "must not be above on_threshold")
        self.add_input("u", n)
        self.add_output("y", n, depends_on=[])
        initial = {"on": 1.0, True: 1.0, "off": 0.0, False: 0.0}.get(self.p.initial)
        if initial is None:
            raise self.fail("initial", f"must be on or off, got {self.p.initial!r}")
        self.initial_discrete_state = [initial] * n
        for i in range(n):
            self.add_zero_crossing(f"on_{i}", "rising")
            self.add_zero_crossing(f"off_{i}", "falling")

    def outputs(self, m, t, x, u, d):
        p = self.p
        return [[m.where(mode, hi, lo) for mode, hi, lo in zip(d, p.on_value, p.off_value)]]

    def zero_crossings(self, m, t, x, u, d):
        p = self.p
        return [c for v, on, off in zip(u[0], p.on_threshold, p.off_threshold)
                for c in (v - on, v - off)]

    def on_event(self, m, t, x, u, d, event):
        kind, index = event.split("_")
        mode = list(d)                   # set even if it is already so (traces: no branch)
        mode[int(index)] = 1.0 if kind == "on" else 0.0
        return Reset(d=mode)


class Quantizer(Block):
    """y = interval round(u / interval) (round half away from zero)."""

    type_name = "quantizer"
    doc = "Quantizer: y = interval round(u / interval). Input `u`, output `y`."
    equations = "y = q round(u / q), q = interval, round half away from zero"
    events = ("Zero crossings sin(pi (u / q - 1/2)) (either direction) per element: zero "
              "at each rounding boundary u = (k + 1/2) q.")
    example = {"interval": 0.5}
    params = (Param("interval", "vector", default=[1.0], minimum=0.0, exclusive_minimum=True,
                    doc="quantization step (unit of u)"), SIZE_FROM_VECTORS)

    def configure(self) -> None:
        n = elements(self, "interval")
        self.add_input("u", n)
        self.add_output("y", n, depends_on=["u"])
        for i in range(n):
            self.add_zero_crossing(f"level_{i}")

    def outputs(self, m, t, x, u):
        return [[q * m.round(v / q) for v, q in zip(u[0], self.p.interval)]]

    def zero_crossings(self, m, t, x, u):
        return [m.sin(m.pi * (v / q - 0.5)) for v, q in zip(u[0], self.p.interval)]


def _passes(m, value, criterion: str, threshold):
    """1.0 where the switch's control passes its criterion, else 0.0."""
    if criterion == ">=":
        return m.where(threshold - value, 0.0, 1.0)
    if criterion == ">":
        return m.where(value - threshold, 1.0, 0.0)
    return m.where(m.abs(value), 1.0, 0.0)                     # "!=0"


class Switch(Block):
    """y = u1 where control passes the criterion, else u2."""

    type_name = "switch"
    doc = ("Switch: y = u1 when `control` passes the criterion (>= threshold, > threshold "
           "or != 0), else u2. Inputs `u1`, `control`, `u2`; output `y`.")
    equations = "y = u1 if control >= threshold (criterion \">=\"; or > threshold, or != 0) else u2"
    events = "Zero crossing control - threshold (or control, for \"!=0\") per element."
    example = {"criterion": ">=", "threshold": 0.0}
    params = (Param("threshold", "vector", default=[0.0], doc="threshold of the control"),
              Param("criterion", "str", default=">=", choices=(">=", ">", "!=0"),
                    structural=True, doc="when u1 passes"), SIZE_FROM_VECTORS)

    def configure(self) -> None:
        n = elements(self, "threshold")
        for name in ("u1", "control", "u2"):
            self.add_input(name, n)
        self.add_output("y", n, depends_on=["u1", "control", "u2"])
        for i in range(n):
            self.add_zero_crossing(f"control_{i}")

    def outputs(self, m, t, x, u):
        return [[m.where(_passes(m, c, self.p.criterion, k), a, b)
                 for a, c, b, k in zip(u[0], u[1], u[2], self.p.threshold)]]

    def zero_crossings(self, m, t, x, u):
        if self.p.criterion == "!=0":
            return list(u[1])
        return [c - k for c, k in zip(u[1], self.p.threshold)]


def compare(m, value, operator: str, constant):
    """1.0 where ``value operator constant`` holds, else 0.0 (branch-free)."""
    difference = value - constant
    return {"<": m.where(-difference, 1.0, 0.0), "<=": m.where(difference, 0.0, 1.0),
            ">": m.where(difference, 1.0, 0.0), ">=": m.where(-difference, 0.0, 1.0),
            "==": m.where(m.abs(difference), 0.0, 1.0),
            "!=": m.where(m.abs(difference), 1.0, 0.0)}[operator]


class Compare(Block):
    """y = 1 where u operator constant holds, else 0."""

    type_name = "compare"
    doc = "Compare to a constant: y = 1 if `u` <operator> `constant`, else 0. Input `u`."
    equations = "y = 1 if u op constant else 0, op one of < <= > >= == !="
    events = "Zero crossing u - constant (either direction) per element."
    example = {"operator": ">=", "constant": 0.5}
    params = (Param("operator", "str", default=">", choices=OPERATORS, structural=True,
                    doc="the comparison"),
              Param("constant", "vector", default=[0.0], doc="what u is compared with"), SIZE_FROM_VECTORS)

    def configure(self) -> None:
        n = elements(self, "constant")
        self.add_input("u", n)
        self.add_output("y", n, depends_on=["u"])
        for i in range(n):
            self.add_zero_crossing(f"u_{i}")

    def outputs(self, m, t, x, u):
        return [[compare(m, v, self.p.operator, c) for v, c in zip(u[0], self.p.constant)]]

    def zero_crossings(self, m, t, x, u):
        return [v - c for v, c in zip(u[0], self.p.constant)]


class Logic(Block):
    """y = 1 or 0: the logic operator over inputs u1..un (nonzero is true)."""

    type_name = "logic"
    doc = ("Logic: y = 1 or 0, `operator` (and, or, xor, not, nand, nor) over `u1`..`un` "
           "(nonzero is true), element-wise. Output `y`.")
    equations = ("b_i = (u_i != 0); and: all b_i, or: any, xor: an odd number, nand: not "
                 "all, nor: none, not: not b_1 (one input)")
    events = "Zero crossing of each input (either direction) per element."
    example = {"operator": "and", "inputs": 2}
    params = (Param("operator", "str", default="and",
                    choices=("and", "or", "xor", "not", "nand", "nor"), structural=True,
                    doc="the operator"),
              Param("inputs", "int", default=2, minimum=1, structural=True,
                    doc="number of input ports (not: 1)"),
              Param("size", "int", default=1, minimum=1, structural=True,
                    doc="elements per port"))

    def configure(self) -> None:
        if self.p.operator == "not" and self.p.inputs != 1:
            raise self.fail("inputs", "must be 1 for operator not")
        names = [f"u{i + 1}" for i in range(self.p.inputs)]
        for name in names:
            self.add_input(name, self.p.size)
        self.add_output("y", self.p.size, depends_on=names)
        for name in names:
            for i in range(self.p.size):
                self.add_zero_crossing(f"{name}_{i}")

    def outputs(self, m, t, x, u):
        result = []
        for i in range(self.p.size):
            truths = [m.where(m.abs(vector[i]), 1.0, 0.0) for vector in u]
            count = truths[0]
            for b in truths[1:]:
                count = count + b
            n = float(len(truths))
            value = {"and": m.where(count - n + 0.5, 1.0, 0.0),
                     "or": m.where(count - 0.5, 1.0, 0.0),
                     "nand": m.where(count - n + 0.5, 0.0, 1.0),
                     "nor": m.where(count - 0.5, 0.0, 1.0),
                     "not": m.where(count - 0.5, 0.0, 1.0),
                     "xor": m.where(m.abs(count - 2.0 * m.floor(count / 2.0)) - 0.5, 1.0, 0.0),
                     }[self.p.operator]
            result.append(value)
        return [result]

    def zero_crossings(self, m, t, x, u):
        return [vector[i] for vector in u for i in range(self.p.size)]
