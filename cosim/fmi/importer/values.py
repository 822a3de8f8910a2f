"""FMI variable types at the FMU boundary: which can be ports, and the exact conversions.

Values travel through a diagram as floats. At the FMU boundary each variable's value is
converted to its FMI type (``to_fmu``) and back (``from_fmu``):

- Real / Float64: as they are.
- Float32: rounded to the nearest float32 (that rounding is the conversion); a finite
  value beyond float32's range is refused (it would become infinite).
- Integer types (FMI 2 Integer and Enumeration: 32 bit; FMI 3 Int8..UInt64, Enumeration:
  64 bit): the value must be integral and inside the type's range, else ``ConversionError``.
- Boolean: exactly 0.0 (false) or 1.0 (true); anything else is refused (a 0.5 is more
  likely a wrong connection than a truth value).

Outputs come back as floats: exact for every integer up to 2**53 in magnitude (all of
Int8..Int32/UInt32). An Int64/UInt64 value beyond 2**53 comes back as a Python ``int``,
carried as it is through the diagram's signal, so an integer FMU input fed by it receives it
exactly (2**63 - 1, -2**63, 2**53 + 1 alike); a double port it meets (a native block, a
Float64 input, the results) takes it as the nearest double, as Python's arithmetic does. A
double that reaches an integer input is converted as above: 2**63 (2**64), the double the
largest Int64 (UInt64) rounds to, is taken as that largest value.
String and Binary variables are start values only (``parameter_value``).
"""
from __future__ import annotations

import ctypes
import math
from typing import Any, Sequence

#: integer types: (minimum, maximum)
INTEGER_RANGES = {
    "Integer": (-2**31, 2**31 - 1), "Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1),
    "Int16": (-2**15, 2**15 - 1), "UInt16": (0, 2**16 - 1), "Int32": (-2**31, 2**31 - 1),
    "UInt32": (0, 2**32 - 1), "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1),
}
FLOAT_TYPES = ("Real", "Float64", "Float32")
#: the types whose variables can be mapped to ports (Enumeration: an integer)
PORT_TYPES = FLOAT_TYPES + tuple(INTEGER_RANGES) + ("Boolean", "Enumeration")
FLOAT32_MAX = 3.4028234663852886e38
#: the ctypes element of each type's value buffer, per FMI major version
CTYPES = {
    2: {"Real": ctypes.c_double, "Integer": ctypes.c_int32, "Enumeration": ctypes.c_int32,
        "Boolean": ctypes.c_int32},
    3: {"Float64": ctypes.c_double, "Float32": ctypes.c_float, "Int8": ctypes.c_int8,
        "UInt8": ctypes.c_uint8, "Int16": ctypes.c_int16, "UInt16": ctypes.c_uint16,
        "Int32": ctypes.c_int32, "UInt32": ctypes.c_uint32, "Int64": ctypes.c_int64,
        "UInt64": ctypes.c_uint64, "Boolean": ctypes.c_bool, "Enumeration": ctypes.c_int64},
}


class ConversionError(ValueError):
    """A diagram value that the FMU variable's type cannot hold (the caller adds the block,
    the variable and the time)."""


def value_range(kind: str, version: int) -> tuple[int, int] | None:
    """The (min, max) of an integer type (Enumeration: Integer in FMI 2, Int64 in FMI 3)."""
    if kind == "Enumeration":
        kind = "Integer" if version == 2 else "Int64"
    return INTEGER_RANGES.get(kind)


def to_fmu(kind: str, version: int, value: float) -> Any:
    """``value`` (a diagram float) as the FMU's ``kind``; raise ``ConversionError``."""
    if kind in ("Real", "Float64"):
        return value
    if kind == "Float32":
        if math.isfinite(value) and abs(value) > FLOAT32_MAX:
            raise ConversionError(f"{value!r} is outside the range of Float32")
        return value
    if kind == "Boolean":
        if value == 0.0 or value == 1.0:
            return value == 1.0
        raise ConversionError(f"{value!r} is not a Boolean (0 or 1)")
    low, high = value_range(kind, version)
    if isinstance(value, int) and not isinstance(value, bool):   # an integer signal: exact
        if not low <= value <= high:
            raise ConversionError(f"{value} is outside the range of {kind} [{low}, {high}]")
        return value
    if not math.isfinite(value) or value != math.floor(value):
        raise ConversionError(f"{value!r} is not an integer, as {kind} needs")
    number = int(value)
    if number == high + 1 and float(high) == value:
        return high       # Int64/UInt64's largest value, which a double rounds up to 2**63
        #                   (2**64): the extreme, carried through a double signal, comes back
    if not low <= number <= high:
        raise ConversionError(f"{value!r} is outside the range of {kind} [{low}, {high}]")
    return number


#: the largest integer magnitude every double holds exactly
EXACT_IN_DOUBLE = 2**53
#: the types whose values may lie beyond it
WIDE_INTEGERS = ("Int64", "UInt64", "Enumeration")


def from_fmu(values: Sequence[Any], kind: str = "Float64") -> list[float | int]:
    """FMU values (numbers or bools) as diagram values: floats, except an Int64/UInt64
    (FMI 3 Enumeration) value beyond 2**53 in magnitude, which stays an ``int`` (exact)."""
    if kind in WIDE_INTEGERS:
        return [int(v) if abs(int(v)) > EXACT_IN_DOUBLE else float(v) for v in values]
    return [float(v) for v in values]


class TypedBuffer:
    """Value references and a value buffer of one FMI type, for one get/set call; ``kind``
    is the type, ``names`` the variable of each value (for error messages)."""

    def __init__(self, kind: str, version: int, value_references: Sequence[int],
                 names: Sequence[str]):
        self.kind = kind
        self.version = version
        self.n = len(value_references)
        self.n_values = len(names)
        self.names = list(names)
        self.vrs = (ctypes.c_uint32 * self.n)(*value_references)
        self.values = (CTYPES[version][kind] * self.n_values)()

    def convert(self, values: Sequence[float]) -> list:
        """Diagram floats as this buffer's type; ``ConversionError`` names the variable."""
        kind, version = self.kind, self.version
        try:
            return [to_fmu(kind, version, v) for v in values]
        except ConversionError:
            for name, v in zip(self.names, values):
                try:
                    to_fmu(kind, version, v)
                except ConversionError as error:
                    raise ConversionError(f"input variable '{name}' ({kind}): {error}") \
                        from None
            raise


def parameter_value(kind: str, version: int, name: str, value: Any) -> Any:
    """A YAML ``parameters`` value as the FMU's ``kind``; ``ValueError`` (the caller makes
    it an ``FmuError``) if it does not fit. Binary is a hex string ('0a1bff'); String a str."""
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind in FLOAT_TYPES and number:
        return float(value)
    if kind == "Boolean" and isinstance(value, bool):
        return value
    if kind == "String" and isinstance(value, str):
        return value
    if kind == "Binary" and isinstance(value, str):
        try:
            return bytes.fromhex(value)
        except ValueError:
            raise ValueError(f"'{name}' is of type Binary: give it as a string of hex "
                             f"digits (e.g. '0a1bff'), got {value!r}") from None
    if value_range(kind, version) is not None and isinstance(value, int) \
            and not isinstance(value, bool):
        low, high = value_range(kind, version)
        if not low <= value <= high:
            raise ValueError(f"'{name}' is of type {kind}: {value} is outside [{low}, {high}]")
        return value
    hint = {"Binary": " (a string of hex digits)", "String": " (a string)",
            "Boolean": " (true or false)"}.get(kind, "")
    raise ValueError(f"'{name}' is of type {kind}{hint}, got {value!r}")


def check_port_type(kind: str, port: str, name: str) -> None:
    """Raise ``ValueError`` unless a ``kind`` variable can be a port."""
    if kind not in PORT_TYPES:
        raise ValueError(f"port '{port}': variable '{name}' is of type {kind}; only numeric "
                         f"and Boolean variables can be mapped to ports (String and Binary "
                         f"ones can be given start values in 'parameters')")

