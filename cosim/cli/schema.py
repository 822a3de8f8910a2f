"""``cosim schema [-o FILE]``: the JSON schema of the diagram format, generated from the
block library and the run settings (for editors: see the README's modeline)."""
from __future__ import annotations

import argparse
from pathlib import Path

from cosim.cli.common import EXIT_OK, add_replace_option
from cosim.core.errors import UsageError


def command_schema(args: argparse.Namespace) -> int:
    """Print (or write) the schema."""
    import json

    from cosim.loading.schema import diagram_schema
    from cosim.output.folder import check_output_file, write_atomic

    if args.output and not Path(args.output).parent.is_dir():
        raise UsageError(f"cosim schema: -o {args.output}: no folder {Path(args.output).parent}")
    if args.output:
        check_output_file(args.output, args.force)
    text = json.dumps(diagram_schema(), indent=2) + "\n"
    if args.output:
        write_atomic(Path(args.output), lambda path: path.write_text(text))
    else:
        print(text, end="")
    return EXIT_OK


def register(subparsers) -> None:
    """Add the schema subcommand."""
    parser = subparsers.add_parser("schema", help="the JSON schema of the diagram format")
    parser.add_argument("-o", "--output", help="write it to this file (default: stdout)")
    add_replace_option(parser)
    parser.set_defaults(handler=command_schema)
