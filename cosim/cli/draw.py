"""``cosim draw DIAGRAM [-o OUT.svg|png|pdf] [--expand [PATH]] [--set PATH=VALUE ...]``:
the diagram as a picture (boxes with their type and named ports, wires along the signal
flow, feedback drawn back under it, each subsystem one box unless ``--expand`` opens it;
see ``cosim.output.drawing``)."""
from __future__ import annotations

import argparse
from pathlib import Path

from cosim.cli.common import EXIT_OK, add_replace_option, add_set_option, overrides, say
from cosim.core.errors import UsageError

FORMATS = ("svg", "png", "pdf")


def output_path(text: str | None, diagram: str, force: bool = False) -> Path:
    """Where the drawing goes: ``-o`` (svg, png or pdf, in an existing folder), or
    ``<diagram name>.svg`` in the current folder (said so). An error before any work if it
    cannot be written, or exists without ``force``."""
    path = Path(text) if text else Path(f"{Path(diagram).stem}.svg")
    if path.suffix.lstrip(".").lower() not in FORMATS:
        raise UsageError(f"cosim draw: -o {path}: the picture's format comes from its "
                         f"suffix: .{', .'.join(FORMATS)}")
    if not path.parent.is_dir():
        raise UsageError(f"cosim draw: -o {path}: no folder {path.parent}")
    from cosim.output.folder import check_output_file
    check_output_file(path, force)         # the output policy: before any work
    return path


def command_draw(args: argparse.Namespace) -> int:
    """Load the diagram and draw it."""
    from cosim.loading.loader import load_diagram
    from cosim.output.drawing import draw
    from cosim.output.folder import write_atomic

    path = output_path(args.output, args.diagram, args.force)
    diagram = load_diagram(args.diagram, overrides(args.set))
    expand = _expand(args.expand, diagram)
    write_atomic(path, lambda temporary: draw(diagram, temporary, expand=expand))
    where = "" if args.output else " (in the current folder: -o chooses another place)"
    closed = [p for p in diagram.subsystems if expand is not True and p not in expand
              and "." not in p]
    boxes = f" ({len(closed)} subsystem(s) drawn as one box each: --expand opens them)" \
        if closed else ""
    say(args, f"{path}: {len(diagram.blocks)} blocks, {len(diagram.connections)} "
              f"connections{boxes}{where}")
    return EXIT_OK


def _expand(names: list[str] | None, diagram) -> bool | set[str]:
    """``--expand`` alone: every subsystem open (True); ``--expand PATH``: those named
    (a path that is not a subsystem of the diagram is a UsageError)."""
    if names is None:
        return set()
    if "" in names:
        return True
    unknown = [n for n in names if n not in diagram.subsystems]
    if unknown:
        known = ", ".join(diagram.subsystems) or "none"
        raise UsageError(f"cosim draw: --expand {unknown[0]}: not a subsystem of the diagram "
                         f"(subsystems: {known})")
    return set(names)


def register(subparsers) -> None:
    """Add the draw subcommand."""
    parser = subparsers.add_parser("draw", help="draw a diagram (SVG, PNG or PDF)")
    parser.add_argument("diagram", help="the YAML diagram file")
    parser.add_argument("-o", "--output", help="the picture: .svg, .png or .pdf "
                                               "(default <diagram name>.svg here)")
    parser.add_argument("--expand", nargs="?", const="", action="append", metavar="PATH",
                        help="draw the inside of subsystem PATH (repeatable; alone: of "
                             "every subsystem). By default each subsystem is one box")
    add_set_option(parser)
    add_replace_option(parser)
    parser.set_defaults(handler=command_draw)
