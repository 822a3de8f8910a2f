"""The math namespace block equations are written against, declared once as a table.

A block's equations call ``m.sin``, ``m.sat``, ``m.where`` ... on the namespace ``m`` they
are handed, never ``math`` or ``numpy`` directly. Each function is one row of
``MATH_FUNCTIONS``: its name, number of arguments, float implementation (the definition),
and the C it becomes. Every user of the namespace reads this table:

- ``FLOAT_MATH``, the namespace the interpreted master hands the blocks (Python floats,
  fastest for the small vectors of a block diagram);
- the tracer (``cosim.codegen.symbolic``), which builds expressions instead of numbers
  and folds constant arguments with the float implementation;
- the Python emitter (the generated loop) and the C emitter (compiled runs, exported
  FMUs), which call ``evaluate`` and ``c_name``; the C helpers are written into the
  generated header ``cosim_generated.h`` from ``c_definition``.

To add a function: add a row here (a float implementation and, unless libm has it, the C
definition of the same operations); nothing else changes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable


def _sat(x: float) -> float:
    """Saturation: x on [-1, 1], sgn(x) outside."""
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


def _sgn(x: float) -> float:
    """Sign: 1, -1, or 0 at 0 (and NaN stays NaN)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x * 0.0


def _where(condition_positive: float, if_true: float, if_false: float) -> float:
    """``if_true`` where ``condition_positive`` > 0, else ``if_false``."""
    return if_true if condition_positive > 0.0 else if_false


def _round(x: float) -> float:
    """Round half away from zero (C's round; Python's round() rounds half to even)."""
    if not math.isfinite(x):
        return x
    whole = float(math.trunc(x))
    return whole + math.copysign(1.0, x) if abs(x - whole) >= 0.5 else whole


def _clip(x: float, low: float, high: float) -> float:
    """x limited to [low, high]."""
    return low if x < low else (high if x > high else x)


# -- the counter-based normal generator (white_noise) -------------------------------------
_MASK64 = (1 << 64) - 1
_GOLDEN = 0x9E3779B97F4A7C15            # SplitMix64's increment
_TWO_PI = 2.0 * math.pi                 # exact (a power-of-two multiple of pi's double)
_EPSILON53 = 2.0 ** -53                 # C's 0x1p-53


def _mix64(z: int) -> int:
    """SplitMix64's output function (Steele, Lea & Flood 2014) on a 64-bit word."""
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return z ^ (z >> 31)


def _normal(seed: float, k: float) -> float:
    """Sample k of the standard normal sequence of ``seed`` (both whole numbers, as
    doubles; truncated toward zero and taken modulo 2^64): counter-based, so any sample
    is computed alone. key = the first output of SplitMix64 seeded with seed; a, b =
    outputs 2k and 2k + 1 of SplitMix64 seeded with key (mix(key + (n + 1) golden));
    u1 = (a >> 11 + 1) 2^-53 in (0, 1], u2 = (b >> 11) 2^-53 in [0, 1); Box-Muller:
    sqrt(-2 log u1) cos(2 pi u2)."""
    key = _mix64((int(seed) + _GOLDEN) & _MASK64)
    n = (2 * int(k)) & _MASK64
    a = _mix64((key + (n + 1) * _GOLDEN) & _MASK64)
    b = _mix64((key + (n + 2) * _GOLDEN) & _MASK64)
    u1 = float((a >> 11) + 1) * _EPSILON53
    u2 = float(b >> 11) * _EPSILON53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(_TWO_PI * u2)


_NORMAL_C = f"""static inline uint64_t cosim_mix64(uint64_t z) {{
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}}
static inline double cosim_normal(double seed, double k) {{
    const uint64_t golden = 0x9E3779B97F4A7C15ULL;
    uint64_t key = cosim_mix64((uint64_t)(int64_t)seed + golden);
    uint64_t n = 2u * (uint64_t)(int64_t)k;
    uint64_t a = cosim_mix64(key + (n + 1u) * golden);
    uint64_t b = cosim_mix64(key + (n + 2u) * golden);
    double u1 = (double)((a >> 11) + 1u) * 0x1p-53;
    double u2 = (double)(b >> 11) * 0x1p-53;
    return sqrt(-2.0 * log(u1)) * cos({_TWO_PI!r} * u2);
}}"""


@dataclass(frozen=True)
class MathFunction:
    """One function of the math namespace.

    ``evaluate`` is the float implementation (the definition); ``c_name`` is what generated
    C calls; ``c_definition`` is the C source of that function when libm does not have it,
    written with the same operations in the same order as ``evaluate``.
    """

    name: str
    arity: int
    evaluate: Callable[..., float]
    c_name: str
    c_definition: str = ""
    doc: str = ""


MATH_FUNCTIONS: tuple[MathFunction, ...] = (
    MathFunction("sin", 1, math.sin, "sin", doc="sine (rad)"),
    MathFunction("cos", 1, math.cos, "cos", doc="cosine (rad)"),
    MathFunction("tan", 1, math.tan, "tan", doc="tangent (rad)"),
    MathFunction("exp", 1, math.exp, "exp", doc="exponential"),
    MathFunction("log", 1, math.log, "log", doc="natural logarithm"),
    MathFunction("sqrt", 1, math.sqrt, "sqrt", doc="square root"),
    MathFunction("log10", 1, math.log10, "log10", doc="base-10 logarithm"),
    MathFunction("sinh", 1, math.sinh, "sinh", doc="hyperbolic sine"),
    MathFunction("cosh", 1, math.cosh, "cosh", doc="hyperbolic cosine"),
    MathFunction("tanh", 1, math.tanh, "tanh", doc="hyperbolic tangent"),
    MathFunction("floor", 1, lambda x: float(math.floor(x)) if math.isfinite(x) else x,
                 "floor", doc="largest whole number <= x"),
    MathFunction("ceil", 1, lambda x: float(math.ceil(x)) if math.isfinite(x) else x,
                 "ceil", doc="smallest whole number >= x"),
    MathFunction("round", 1, _round, "round", doc=_round.__doc__),
    MathFunction("atan2", 2, math.atan2, "atan2", doc="atan2(y, x), rad in (-pi, pi]"),
    MathFunction("asin", 1, math.asin, "asin", doc="arc sine (rad)"),
    MathFunction("acos", 1, math.acos, "acos", doc="arc cosine (rad)"),
    MathFunction("atan", 1, math.atan, "atan", doc="arc tangent (rad)"),
    MathFunction("abs", 1, abs, "fabs", doc="absolute value"),
    MathFunction("min", 2, min, "cosim_min",
                 "static inline double cosim_min(double a, double b) "
                 "{ return b < a ? b : a; }",
                 doc="smaller of two (the first unless the second is strictly smaller)"),
    MathFunction("max", 2, max, "cosim_max",
                 "static inline double cosim_max(double a, double b) "
                 "{ return b > a ? b : a; }",
                 doc="larger of two (the first unless the second is strictly larger)"),
    MathFunction("sat", 1, _sat, "cosim_sat",
                 "static inline double cosim_sat(double x) "
                 "{ return x < -1.0 ? -1.0 : (x > 1.0 ? 1.0 : x); }",
                 doc=_sat.__doc__),
    MathFunction("sgn", 1, _sgn, "cosim_sgn",
                 "static inline double cosim_sgn(double x) "
                 "{ return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : x * 0.0); }",
                 doc=_sgn.__doc__),
    MathFunction("where", 3, _where, "cosim_where",
                 "static inline double cosim_where(double c, double a, double b) "
                 "{ return c > 0.0 ? a : b; }",
                 doc=_where.__doc__),
    MathFunction("normal", 2, _normal, "cosim_normal", _NORMAL_C, doc=_normal.__doc__),
    MathFunction("clip", 3, _clip, "cosim_clip",
                 "static inline double cosim_clip(double x, double lo, double hi) "
                 "{ return x < lo ? lo : (x > hi ? hi : x); }",
                 doc=_clip.__doc__),
)

#: the rows of the table by name
MATH_BY_NAME: dict[str, MathFunction] = {f.name: f for f in MATH_FUNCTIONS}
#: constants of the namespace (plain floats everywhere, also when traced)
MATH_CONSTANTS: dict[str, float] = {"pi": math.pi}


class FloatMath:
    """The math namespace on Python floats: every row's ``evaluate``, and the constants."""

    def __init__(self) -> None:
        for function in MATH_FUNCTIONS:
            setattr(self, function.name, function.evaluate)
        for name, value in MATH_CONSTANTS.items():
            setattr(self, name, value)


FLOAT_MATH = FloatMath()
