"""The conversions at the FMU boundary (cosim.fmi.importer.values), value by value."""
from __future__ import annotations

import math

import pytest

from cosim.fmi.importer.values import ConversionError, parameter_value, to_fmu


@pytest.mark.parametrize("kind, version, value, expected", [
    ("Float64", 3, 0.1, 0.1),
    ("Real", 2, -1e300, -1e300),
    ("Float32", 3, 1e38, 1e38),                      # rounded by the float32 buffer
    ("Float32", 3, math.inf, math.inf),             # infinite stays infinite
    ("Int8", 3, -128.0, -128), ("Int8", 3, 127.0, 127),
    ("UInt8", 3, 255.0, 255), ("UInt16", 3, 65535.0, 65535),
    ("Int32", 3, -2.0**31, -2**31), ("UInt32", 3, 2.0**32 - 1, 2**32 - 1),
    ("Int64", 3, -2.0**63, -2**63), ("UInt64", 3, 2.0**63, 2**63),
    # the largest Int64 / UInt64 reach a double signal as 2**63 / 2**64: carried back
    ("Int64", 3, float(2**63 - 1), 2**63 - 1), ("UInt64", 3, float(2**64 - 1), 2**64 - 1),
    ("Integer", 2, 2.0**31 - 1, 2**31 - 1),
    ("Enumeration", 2, 3.0, 3), ("Enumeration", 3, 2.0**40, 2**40),
    ("Boolean", 2, 1.0, True), ("Boolean", 3, 0.0, False), ("Boolean", 3, -0.0, False),
])
def test_values_the_type_holds(kind, version, value, expected):
    assert to_fmu(kind, version, value) == expected


@pytest.mark.parametrize("kind, version, value, says", [
    ("Float32", 3, 1e39, "outside the range of Float32"),
    ("Int8", 3, 128.0, "outside the range of Int8 [-128, 127]"),
    ("UInt8", 3, -1.0, "outside the range of UInt8"),
    ("Int32", 3, 0.5, "not an integer"),
    ("Int64", 3, math.nextafter(2.0**63, math.inf), "outside the range of Int64"),
    ("UInt64", 3, math.nextafter(2.0**64, math.inf), "outside the range of UInt64"),
    ("Int64", 3, math.nextafter(-2.0**63, -math.inf), "outside the range of Int64"),
    ("Int16", 3, math.nan, "not an integer"),
    ("Integer", 2, math.inf, "not an integer"),
    ("Enumeration", 2, 2.0**31, "outside the range of Enumeration"),
    ("Boolean", 3, 0.5, "not a Boolean (0 or 1)"),
    ("Boolean", 2, 2.0, "not a Boolean (0 or 1)"),
])
def test_values_the_type_cannot_hold(kind, version, value, says):
    with pytest.raises(ConversionError, match=says.replace("[", r"\[").replace("(", r"\(")
                       .replace(")", r"\)")):
        to_fmu(kind, version, value)


def test_parameter_values():
    assert parameter_value("Binary", 3, "b", "0a1bff") == b"\x0a\x1b\xff"
    assert parameter_value("String", 3, "s", "hello") == "hello"
    assert parameter_value("UInt8", 3, "n", 7) == 7 and parameter_value("Real", 2, "k", 2) == 2.0
    for kind, value in (("Binary", 12), ("Binary", "0g"), ("String", 3), ("Boolean", 1),
                        ("Int8", 1.5), ("Int8", -129), ("Float64", "x")):
        with pytest.raises(ValueError):
            parameter_value(kind, 3, "v", value)
