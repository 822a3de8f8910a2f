"""``cosim blocks [DIAGRAM]``: every block type a diagram may name, where it comes from (the
library, an entry point, the diagram's ``library:``, cosim's own ``fmu``, ``ssp`` and
``subsystem``) with its parameters, then the master's options any block entry may carry."""
from __future__ import annotations

import argparse

from cosim.cli.common import EXIT_OK


def command_blocks(args: argparse.Namespace) -> int:
    """List every block type: its origin and doc line, then each parameter with kind, unit
    and default. With a diagram, the types of its ``library:`` too."""
    import json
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
    listed = {name: (entry.origin, entry.cls) for name, entry in types.items()}
    listed.update({name: ("cosim", cls) for name, cls in _loader_classes().items()})
    for name, (origin, cls) in sorted(listed.items()):
        print(f"{name} ({origin}): {cls.doc}")
        for p in cls.params:
            default = "" if p.default is None or p.default is REQUIRED \
                else f" = {json.dumps(p.default)}"
            unit = f" [{p.unit}]" if p.unit else ""
            print(f"    {p.name} ({p.kind}){unit}{default}  {p.doc}")
    for name, what in sorted(LOADER_TYPES.items()):
        if name not in listed:
            print(f"{name} (cosim): {what}")
    print("master options (any block's entry, beside its type and parameters):")
    for line in MASTER_OPTIONS:
        print(f"    {line}")
    return EXIT_OK


def _loader_classes() -> dict:
    """The classes of cosim's own ``fmu`` and ``ssp`` types, for their parameters."""
    from cosim.fmi.importer.block import CoSimulationFmu
    from cosim.ssp.system_block import SspSystem
    return {"fmu": CoSimulationFmu, "ssp": SspSystem}


#: the options of cosim.core.block_options, as ``cosim blocks`` lists them
MASTER_OPTIONS = (
    "sample_time (float) [s]  sampled: inputs read at offset + j T, outputs held between "
    "(a whole multiple of the step; for a discrete block, one with update, its sample "
    "period: any value, the master lands on each instant)",
    "sample_offset (float) [s] = 0.0  the first sample instant",
    "extrapolation (int) = 1  blocks that step themselves (co-simulation FMUs): order 0, 1 "
    "or 2 of the prediction of their inputs over a step",
)


def register(subparsers) -> None:
    """Add the blocks subcommand."""
    parser = subparsers.add_parser("blocks", help="list the block types and where each "
                                                  "comes from")
    parser.add_argument("diagram", nargs="?", default=None,
                        help="a diagram whose library: types are listed too")
    parser.set_defaults(handler=command_blocks)
