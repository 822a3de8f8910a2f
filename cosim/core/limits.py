"""Limits on what a file from someone else may ask of cosim: sizes, counts, depths.

Every limit has a default, chosen well above what a real diagram, FMU or SSP needs and well
below what exhausts a machine, and an environment variable that raises (or lowers) it:
``COSIM_MAX_PORT_SIZE=5000000 cosim run big.yaml``. ``limit(name)`` reads the variable each
time, so a test or a long-lived process can change it. docs/security.md lists them.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from cosim.core.errors import UsageError

MIB = 1 << 20


@dataclass(frozen=True)
class Limit:
    """One limit: its name, default and what it bounds (with the unit)."""

    name: str
    default: int
    bounds: str

    @property
    def variable(self) -> str:
        """The environment variable that sets it: ``COSIM_MAX_<NAME>``."""
        return f"COSIM_MAX_{self.name.upper()}"


LIMITS: dict[str, Limit] = {limit.name: limit for limit in (
    Limit("yaml_bytes", 16 * MIB, "size of a YAML diagram file (bytes)"),
    Limit("yaml_values", 1_000_000, "values of a YAML document, aliases expanded (count)"),
    Limit("yaml_depth", 100, "nesting depth of lists and mappings in a YAML document"),
    Limit("number_chars", 100, "characters of one number in a YAML document"),
    Limit("port_size", 1_000_000, "elements of one block port (count)"),
    Limit("fmu_variables", 200_000, "variables declared by one modelDescription.xml (count)"),
    Limit("xml_bytes", 64 * MIB, "size of one XML member: modelDescription.xml, .ssd (bytes)"),
    Limit("member_bytes", 512 * MIB, "uncompressed size of one FMU or SSP member (bytes)"),
    Limit("archive_bytes", 2048 * MIB, "uncompressed size of all members extracted from one "
                                       "FMU or SSP (bytes)"),
    Limit("archive_members", 10_000, "members of one FMU or SSP archive (count)"),
    Limit("compression_ratio", 200, "uncompressed / compressed size of a member over 1 MiB"),
)}


def limit(name: str) -> int:
    """The limit ``name`` in force: its environment variable if set, else its default."""
    entry = LIMITS[name]
    text = os.environ.get(entry.variable)
    if text is None or text.strip() == "":
        return entry.default
    try:
        value = int(text.replace("_", ""))
    except ValueError:
        raise UsageError(f"{entry.variable}={text!r}: expected a whole number "
                         f"(the default is {entry.default})") from None
    if value < 1:
        raise UsageError(f"{entry.variable}={text!r}: must be at least 1")
    return value


def how_to_raise(name: str) -> str:
    """The hint a refusal ends with: ``(limit 100; set COSIM_MAX_YAML_DEPTH to raise it)``."""
    return f"(limit {limit(name)}; set {LIMITS[name].variable} to raise it)"
