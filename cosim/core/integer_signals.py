"""Integer signals wider than a double: where an Int64/UInt64 output meets a double port.

An FMU's Int64/UInt64 output carries a value beyond 2**53 as a Python ``int`` (exact), so
an integer input of another FMU receives it exactly. Any other port (a native block, a
Float64 input) takes it as the nearest double: ``Diagram.check`` warns once per connection
(``integer_width_warning``), before the run.
"""
from __future__ import annotations

import logging

LOG = logging.getLogger("cosim.core")

#: the largest integer magnitude every double holds exactly
EXACT_IN_DOUBLE = 2**53


def integer_width_warning(source: str, target: str, source_block, target_block,
                          source_port: str, target_port: str) -> str | None:
    """The warning for a connection ``source`` -> ``target`` (``block.port`` texts) whose
    source port carries 64-bit integers (``Block.wide_integer_outputs``) into a port that
    does not take them exactly (``Block.wide_integer_inputs``), or None."""
    if source_port not in source_block.wide_integer_outputs():
        return None
    if target_port in target_block.wide_integer_inputs():
        return None
    return (f"connection {source} -> {target}: {source} carries Int64/UInt64 values; "
            f"one beyond 2**53 in magnitude reaches {target} (a double port) as the nearest "
            f"double (exact only into an FMU's Int64/UInt64 input)")
