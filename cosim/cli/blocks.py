"""``cosim blocks``: the block library with each type's parameters."""
from __future__ import annotations

import argparse
import json

from cosim.cli.common import EXIT_OK


def command_blocks(args: argparse.Namespace) -> int:
    """List every block type: its doc line, then each parameter with kind, unit and default."""
    from cosim.core.block import REQUIRED
    from cosim.loading.library import library_classes

    for name, cls in sorted(library_classes().items()):
        print(f"{name}: {cls.doc}")
        for p in cls.params:
            default = "" if p.default is None or p.default is REQUIRED \
                else f" = {json.dumps(p.default)}"
            unit = f" [{p.unit}]" if p.unit else ""
            print(f"    {p.name} ({p.kind}){unit}{default}  {p.doc}")
    return EXIT_OK


def register(subparsers) -> None:
    """Add the blocks subcommand."""
    parser = subparsers.add_parser("blocks", help="list the block library")
    parser.set_defaults(handler=command_blocks)
