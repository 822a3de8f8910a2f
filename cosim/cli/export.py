"""``cosim export-fmu DIAGRAM --block NAME [--block ...] -o OUT [--fmi 2|3]
[--interface cs|me|both] [--set PATH=VALUE ...]``: export blocks as a native C FMU."""
from __future__ import annotations

import argparse

from cosim.cli.common import EXIT_OK, add_replace_option, add_set_option, overrides, say


def command_export_fmu(args: argparse.Namespace) -> int:
    """cosim export-fmu: export blocks of a diagram as one FMU."""
    from cosim.fmi.exporter.package import export_fmu
    from cosim.loading.loader import load_diagram

    from cosim.output.folder import check_output_file

    check_output_file(args.output, args.force)          # before loading or compiling
    diagram = load_diagram(args.diagram, overrides(args.set))
    fmu = export_fmu(diagram, args.block, args.output, fmi_version=args.fmi,
                     interface=args.interface)
    model = fmu.model
    say(args, f"{fmu.path}: FMI {fmu.fmi_version} {'+'.join(i.upper() for i in fmu.interfaces)}, "
          f"blocks {', '.join(model.names)}: {len(model.inputs)} inputs, "
          f"{len(model.outputs)} outputs, {len(model.params)} parameters, "
          f"{len(model.states)} states")
    return EXIT_OK


def register(subparsers) -> None:
    """Add the export-fmu subcommand."""
    parser = subparsers.add_parser("export-fmu", help="export blocks as a native C FMU")
    parser.add_argument("diagram", help="the YAML diagram file")
    parser.add_argument("--block", action="append", required=True, metavar="NAME",
                        help="a block to export (repeat for a group)")
    parser.add_argument("-o", "--output", required=True, help="the .fmu file to write")
    parser.add_argument("--fmi", choices=("2", "3"), default="2", help="FMI version (default 2)")
    parser.add_argument("--interface", choices=("cs", "me", "both"), default="both",
                        help="Co-Simulation, Model Exchange or both (default both)")
    add_set_option(parser, "override a diagram value before exporting")
    add_replace_option(parser)
    parser.set_defaults(handler=command_export_fmu)
