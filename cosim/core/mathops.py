"""The math namespace block equations are written against.

A block's equations call ``m.sin``, ``m.sat``, ``m.where`` ... on the namespace ``m`` they
are handed, never ``math`` or ``numpy`` directly. The master hands them ``FLOAT_MATH``
(plain Python floats, fastest for the small vectors of a block diagram); the code
generator hands them a symbolic namespace (``cosim.codegen.symbolic.SYMBOLIC_MATH``) and traces the
same functions into expressions, so Python and generated C cannot drift apart.
"""
from __future__ import annotations

import math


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


def _clip(x: float, low: float, high: float) -> float:
    return low if x < low else (high if x > high else x)


class FloatMath:
    """Math on Python floats."""

    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    tan = staticmethod(math.tan)
    exp = staticmethod(math.exp)
    log = staticmethod(math.log)
    sqrt = staticmethod(math.sqrt)
    atan2 = staticmethod(math.atan2)
    asin = staticmethod(math.asin)
    acos = staticmethod(math.acos)
    atan = staticmethod(math.atan)
    abs = staticmethod(abs)
    min = staticmethod(min)
    max = staticmethod(max)
    sat = staticmethod(_sat)
    sgn = staticmethod(_sgn)
    where = staticmethod(_where)
    clip = staticmethod(_clip)
    pi = math.pi


FLOAT_MATH = FloatMath()
