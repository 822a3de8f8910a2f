"""``cosim export-ssp DIAGRAM -o SYSTEM.ssp [--group NAME=A,B ...] [--fmi 2|3]
[--interface cs|me|both]`` and ``cosim import-ssp SYSTEM.ssp -o DIAGRAM.yaml``: SSP 1.0
systems of FMUs out and in (``cosim run SYSTEM.ssp`` runs one)."""
from __future__ import annotations

import argparse

from cosim.cli.common import EXIT_OK, add_replace_option, add_set_option, overrides, say


def command_export_ssp(args: argparse.Namespace) -> int:
    """cosim export-ssp: the diagram as an SSP of FMUs."""
    from cosim.loading.loader import load_diagram
    from cosim.ssp.writer import export_ssp, parse_groups

    from cosim.output.folder import check_output_file

    groups = parse_groups(args.group)                     # before loading anything
    check_output_file(args.output, args.force)
    diagram = load_diagram(args.diagram, overrides(args.set))
    exported = export_ssp(diagram, args.output, groups, fmi_version=args.fmi,
                          interface=args.interface)
    parts = "; ".join(f"{name}: {', '.join(blocks)}"
                      for name, blocks in exported.components.items())
    say(args, f"{exported.path}: {len(exported.components)} FMUs (FMI {args.fmi}, "
              f"{args.interface}), {exported.connections} connections; {parts}")
    if exported.unknown_units:
        say(args, f"  units without an SSP definition, left off their connectors: "
                  f"{', '.join(exported.unknown_units)}")
    return EXIT_OK


def command_import_ssp(args: argparse.Namespace) -> int:
    """cosim import-ssp: an SSP as a YAML diagram with its FMUs beside it."""
    from pathlib import Path

    from cosim.core.errors import OutputError
    from cosim.output.folder import check_output_file
    from cosim.ssp.importer import fmu_folder, import_ssp

    check_output_file(args.output, args.force)
    fmus = fmu_folder(Path(args.output))
    if fmus.is_symlink():
        raise OutputError(f"-o {args.output}: its FMU folder {fmus} is a symbolic link; "
                          f"cosim does not write through links")
    if fmus.is_dir() and any(fmus.iterdir()) and not args.force:
        raise OutputError(f"-o {args.output}: its FMU folder {fmus} already holds files; "
                          f"add --force to replace the FMUs there, or choose another -o")
    data = import_ssp(args.ssp, args.output)
    say(args, f"{args.output}: {len(data['blocks'])} blocks, {len(data['connections'])} "
              f"connections; FMUs in {fmu_folder(Path(args.output))}")
    return EXIT_OK


def register(subparsers) -> None:
    """Add the export-ssp and import-ssp subcommands."""
    parser = subparsers.add_parser("export-ssp", help="export a diagram as an SSP of FMUs")
    parser.add_argument("diagram", help="the YAML diagram file")
    parser.add_argument("-o", "--output", required=True, help="the .ssp file to write")
    parser.add_argument("--group", action="append", metavar="NAME=BLOCK,BLOCK",
                        help="blocks exported together as the FMU NAME (repeat; the other "
                             "blocks are grouped by the default rule, docs/ssp.md)")
    parser.add_argument("--fmi", choices=("2", "3"), default="2", help="FMI version (default 2)")
    parser.add_argument("--interface", choices=("cs", "me", "both"), default="both",
                        help="the FMUs' interfaces (default both: CS for other tools, ME so "
                             "that cosim's continuous coupling runs the SSP as the diagram)")
    add_set_option(parser, "override a diagram value before exporting")
    add_replace_option(parser)
    parser.set_defaults(handler=command_export_ssp)

    parser = subparsers.add_parser("import-ssp", help="an SSP as an editable YAML diagram")
    parser.add_argument("ssp", help="the .ssp file")
    parser.add_argument("-o", "--output", required=True, help="the YAML diagram to write")
    add_replace_option(parser)
    parser.set_defaults(handler=command_import_ssp)
