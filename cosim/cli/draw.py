"""``cosim draw DIAGRAM [-o OUT.svg|png|pdf] [--set PATH=VALUE ...]``: the diagram as a
picture (boxes with their type and named ports, wires along the signal flow, feedback
drawn back under it; see ``cosim.output.drawing``)."""
from __future__ import annotations

import argparse
from pathlib import Path

from cosim.cli.common import EXIT_OK, add_set_option, overrides, say
from cosim.core.errors import UsageError

FORMATS = ("svg", "png", "pdf")


def output_path(text: str | None, diagram: str) -> Path:
    """Where the drawing goes: ``-o`` (svg, png or pdf, in an existing folder), or
    ``<diagram name>.svg`` here. A UsageError before any work if it cannot be written."""
    path = Path(text) if text else Path(f"{Path(diagram).stem}.svg")
    if path.suffix.lstrip(".").lower() not in FORMATS:
        raise UsageError(f"cosim draw: -o {path}: the picture's format comes from its "
                         f"suffix: .{', .'.join(FORMATS)}")
    if not path.parent.is_dir():
        raise UsageError(f"cosim draw: -o {path}: no folder {path.parent}")
    from cosim.output.folder import check_writable_file   # when the command runs
    check_writable_file(path)              # not a folder, writable: before any work
    return path


def command_draw(args: argparse.Namespace) -> int:
    """Load the diagram and draw it."""
    from cosim.loading.loader import load_diagram
    from cosim.output.drawing import draw

    path = output_path(args.output, args.diagram)
    diagram = load_diagram(args.diagram, overrides(args.set))
    draw(diagram, path)
    say(args, f"{path}: {len(diagram.blocks)} blocks, {len(diagram.connections)} connections")
    return EXIT_OK


def register(subparsers) -> None:
    """Add the draw subcommand."""
    parser = subparsers.add_parser("draw", help="draw a diagram (SVG, PNG or PDF)")
    parser.add_argument("diagram", help="the YAML diagram file")
    parser.add_argument("-o", "--output", help="the picture: .svg, .png or .pdf "
                                               "(default <diagram name>.svg here)")
    add_set_option(parser)
    parser.set_defaults(handler=command_draw)
