"""``cosim blocks``: every block type a diagram may name (the library, ``fmu`` and
``ssp``) with its parameters, then the master's options any block entry may carry."""
from __future__ import annotations

import argparse
import json

from cosim.cli.common import EXIT_OK


def command_blocks(args: argparse.Namespace) -> int:
    """List every block type: its doc line, then each parameter with kind, unit and default."""
    from cosim.core.block import REQUIRED
    from cosim.loading.schema import block_types

    for name, cls in sorted(block_types().items()):
        print(f"{name}: {cls.doc}")
        for p in cls.params:
            default = "" if p.default is None or p.default is REQUIRED \
                else f" = {json.dumps(p.default)}"
            unit = f" [{p.unit}]" if p.unit else ""
            print(f"    {p.name} ({p.kind}){unit}{default}  {p.doc}")
    print("master options (any block's entry, beside its type and parameters):")
    for line in MASTER_OPTIONS:
        print(f"    {line}")
    return EXIT_OK


#: the options of cosim.core.block_options, as ``cosim blocks`` lists them
MASTER_OPTIONS = (
    "sample_time (float) [s]  sampled: inputs read at offset + j T, outputs held between "
    "(a whole multiple of the step)",
    "sample_offset (float) [s] = 0.0  the first sample instant (a whole multiple of the step)",
    "extrapolation (int) = 1  blocks that step themselves (co-simulation FMUs): order 0, 1 "
    "or 2 of the prediction of their inputs over a step",
)


def register(subparsers) -> None:
    """Add the blocks subcommand."""
    parser = subparsers.add_parser("blocks", help="list the block library")
    parser.set_defaults(handler=command_blocks)
