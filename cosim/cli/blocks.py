"""``cosim blocks [DIAGRAM]``: every block type, where it comes from, and its parameters."""
from __future__ import annotations

import argparse
import json

from cosim.cli.common import EXIT_OK


def command_blocks(args: argparse.Namespace) -> int:
    """List every block type: its origin and doc line, then each parameter with kind, unit
    and default. With a diagram, the types of its ``library:`` too."""
    from pathlib import Path

    from cosim.core.block import REQUIRED
    from cosim.loading.library import LOADER_TYPES, library_types, reserved_types
    from cosim.loading.user_library import with_diagram_libraries
    from cosim.loading.yamlsource import load_yaml

    types = library_types()
    if args.diagram:
        data, lines = load_yaml(args.diagram)
        listed = data.get("library") if isinstance(data, dict) else None
        types = reserved_types(with_diagram_libraries(
            types, listed, lines.file,
            lambda i: lines.line("library", *(() if i is None else (i,))),
            Path(args.diagram).parent), lines.file, lines.line("library"))
    for name, entry in sorted(types.items()):
        cls = entry.cls
        print(f"{name} ({entry.origin}): {cls.doc}")
        for p in cls.params:
            default = "" if p.default is None or p.default is REQUIRED \
                else f" = {json.dumps(p.default)}"
            unit = f" [{p.unit}]" if p.unit else ""
            print(f"    {p.name} ({p.kind}){unit}{default}  {p.doc}")
    for name, what in sorted(LOADER_TYPES.items()):
        print(f"{name} (cosim): {what}")
    return EXIT_OK


def register(subparsers) -> None:
    """Add the blocks subcommand."""
    parser = subparsers.add_parser("blocks", help="list the block types and where each "
                                                  "comes from")
    parser.add_argument("diagram", nargs="?", default=None,
                        help="a diagram whose library: types are listed too")
    parser.set_defaults(handler=command_blocks)
