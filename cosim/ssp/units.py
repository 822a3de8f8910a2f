"""Unit strings of cosim's ports (``N.m``, ``rad/s``, ``m/s2``, ``1/s``) as the SI base-unit
exponents an ssc:Unit needs; a unit outside this small table is left without one."""
from __future__ import annotations

import math
import re

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
#: symbol -> (exponents over BASE, factor to SI)
SYMBOLS: dict[str, tuple[tuple[int, ...], float]] = {
    "kg": ((1, 0, 0, 0, 0, 0, 0, 0), 1.0), "m": ((0, 1, 0, 0, 0, 0, 0, 0), 1.0),
    "s": ((0, 0, 1, 0, 0, 0, 0, 0), 1.0), "A": ((0, 0, 0, 1, 0, 0, 0, 0), 1.0),
    "K": ((0, 0, 0, 0, 1, 0, 0, 0), 1.0), "mol": ((0, 0, 0, 0, 0, 1, 0, 0), 1.0),
    "cd": ((0, 0, 0, 0, 0, 0, 1, 0), 1.0), "rad": ((0, 0, 0, 0, 0, 0, 0, 1), 1.0),
    "deg": ((0, 0, 0, 0, 0, 0, 0, 1), math.pi / 180.0),
    "N": ((1, 1, -2, 0, 0, 0, 0, 0), 1.0), "Hz": ((0, 0, -1, 0, 0, 0, 0, 0), 1.0),
    "J": ((1, 2, -2, 0, 0, 0, 0, 0), 1.0), "W": ((1, 2, -3, 0, 0, 0, 0, 0), 1.0),
    "Pa": ((1, -1, -2, 0, 0, 0, 0, 0), 1.0), "g": ((1, 0, 0, 0, 0, 0, 0, 0), 1e-3),
    "mm": ((0, 1, 0, 0, 0, 0, 0, 0), 1e-3), "ms": ((0, 0, 1, 0, 0, 0, 0, 0), 1e-3),
}
FACTOR = re.compile(r"([A-Za-z]+)(-?\d+)?$")


def _product(text: str, sign: int, exponents: list[int]) -> float | None:
    factor = 1.0
    for part in text.split("."):
        if part == "1":
            continue
        match = FACTOR.match(part)
        if not match or match.group(1) not in SYMBOLS:
            return None
        power = sign * int(match.group(2) or 1)
        base, scale = SYMBOLS[match.group(1)]
        for i, e in enumerate(base):
            exponents[i] += e * power
        factor *= scale ** power
    return factor


def si_exponents(unit: str) -> tuple[dict[str, int], float] | None:
    """``{"kg": 1, "m": 2, "s": -2}`` and the factor to SI for ``N.m``; None if unknown."""
    parts = unit.split("/")
    if not unit or len(parts) > 2:
        return None
    exponents = [0] * len(BASE)
    factor = _product(parts[0], 1, exponents)
    below = _product(parts[1], -1, exponents) if len(parts) == 2 else 1.0
    if factor is None or below is None:
        return None
    return {b: e for b, e in zip(BASE, exponents) if e}, factor * below
