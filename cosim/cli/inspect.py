"""``cosim inspect FILE.fmu``: what an FMU offers, for writing its ``type: fmu`` block.

Prints the FMI version, interfaces and their capability flags, the default experiment,
then the inputs, outputs and parameters with type (and an FMI 3 array's dimensions), unit,
start value and description, and a YAML block to start from (every numeric and Boolean
input and output in it). A diagram resolves an FMU's ``path`` from its own folder, not
the shell's: the pasted block has the FMU's absolute path (right wherever the YAML is), or,
with ``--relative-to DIR`` (the YAML's folder), the path from there.
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import TYPE_CHECKING, Iterable

from cosim.cli.common import EXIT_OK
from cosim.core.errors import UsageError

if TYPE_CHECKING:
    from cosim.fmi.importer.description import FmuFile

CAPABILITIES = ("canHandleVariableCommunicationStepSize", "fixedInternalStepSize",
                "canGetAndSetFMUstate", "canSerializeFMUstate", "providesDirectionalDerivative",
                "needsCompletedIntegratorStep", "canBeInstantiatedOnlyOncePerProcess")


def describe(fmu: FmuFile, relative_to: Path | None = None) -> list[str]:
    """The lines ``cosim inspect`` prints; the pasted path is relative to ``relative_to``
    (a YAML file's folder) if given, else absolute."""
    d = fmu.description
    lines = [f"{fmu.path}: FMI {d.fmiVersion}, model '{d.modelName}'"
             + (f" by {d.generationTool}" if d.generationTool else "")]
    if d.description:
        lines.append(f"  {d.description}")
    for key, interface in (("cs", d.coSimulation), ("me", d.modelExchange)):
        if interface is None:
            continue
        name = "Co-Simulation" if key == "cs" else "Model Exchange"
        flags = [f"{c}={_value(getattr(interface, c))}" for c in CAPABILITIES
                 if hasattr(interface, c) and getattr(interface, c) not in (None, False)]
        binary = "binary for this platform" if _has_binary(fmu, key) else \
            "NO binary for this platform"
        lines.append(f"  interface {key} ({name}): model identifier "
                     f"{interface.modelIdentifier}; {binary}"
                     + (f"; {', '.join(flags)}" if flags else ""))
    indicators = d.numberOfEventIndicators if fmu.version == 2 else len(d.eventIndicators)
    lines.append(f"  continuous states: {fmu.state_count()}, event indicators: {indicators}")
    e = d.defaultExperiment
    if e is not None:
        parts = [f"{k}={getattr(e, k)}" for k in ("startTime", "stopTime", "stepSize",
                                                    "tolerance") if getattr(e, k) is not None]
        lines.append(f"  default experiment: {', '.join(parts) or 'none'}")
    groups = (("inputs", ("input",)), ("outputs", ("output",)),
              ("parameters", ("parameter", "structuralParameter")),
              ("calculated parameters", ("calculatedParameter",)))
    for title, causalities in groups:
        variables = [v for v in d.modelVariables if v.causality in causalities]
        lines.append(f"  {title} ({len(variables)}):")
        lines += [f"    {line}" for line in _variables(variables)]
    lines += _yaml_hint(fmu, pasted_path(fmu.path, relative_to))
    return lines


def _has_binary(fmu: FmuFile, interface: str) -> bool:
    try:
        fmu.check_binary(interface)
    except Exception:
        return False
    return True


def _value(value) -> str:
    return "true" if value is True else str(value)


def _variables(variables: Iterable) -> list[str]:
    rows = []
    for v in variables:
        unit = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
        row = f"{v.name}  {v.type}{_dimensions(v)}" + (f" [{unit}]" if unit else "")
        if v.start is not None:
            row += f" = {v.start}"
        row += f"  ({v.variability})"
        if v.description:
            row += f"  {v.description}"
        rows.append(row)
    return rows or ["(none)"]


def _dimensions(variable) -> str:
    """An array's dimensions, '[3]' or '[n = 3]' (sized by a structural parameter), or ''."""
    if not variable.dimensions:
        return ""
    sizes = []
    for dimension in variable.dimensions:
        if dimension.start is not None:
            sizes.append(str(dimension.start))
        else:
            size = dimension.variable
            sizes.append(f"{size.name} = {size.start}" if size is not None else "?")
    return "[" + ", ".join(sizes) + "]"


def pasted_path(path: Path, relative_to: Path | None) -> str:
    """The FMU's path as a diagram in ``relative_to`` reads it (absolute without one)."""
    absolute = Path(path).resolve()
    if relative_to is None:
        return str(absolute)
    return os.path.relpath(absolute, Path(relative_to).resolve())


def _yaml_hint(fmu: FmuFile, path: str) -> list[str]:
    from cosim.fmi.importer.values import PORT_TYPES
    inputs = [v.name for v in fmu.description.modelVariables
              if v.causality == "input" and v.type in PORT_TYPES]
    outputs = [v.name for v in fmu.description.modelVariables
               if v.causality == "output" and v.type in PORT_TYPES]
    listed = lambda names: "[" + ", ".join(f'"{n}"' for n in names) + "]"
    if not fmu.interfaces():
        return ["  no block to paste: the FMU offers neither Co-Simulation nor Model "
                "Exchange (Scheduled Execution only, or nothing), which cosim cannot run"]
    lines = ["  a block for it (group the variables into ports as you need):",
             "    my_fmu:", "      type: fmu", f"      path: {path}",
             f"      interface: {fmu.interfaces()[0]}"]
    if inputs:
        lines.append(f"      inputs:  {{u: {listed(inputs)}}}")
    if outputs:
        lines.append(f"      outputs: {{y: {listed(outputs)}}}")
    return lines


def command_inspect(args: argparse.Namespace) -> int:
    """cosim inspect FILE.fmu"""
    from cosim.fmi.importer.description import open_fmu
    if args.relative_to is not None and not Path(args.relative_to).is_dir():
        raise UsageError(f"cosim inspect: --relative-to {args.relative_to}: not a folder "
                         f"(give the folder of the YAML file the block goes into)")
    print("\n".join(describe(open_fmu(args.fmu), args.relative_to)))
    return EXIT_OK


def register(subparsers) -> None:
    """Add the inspect subcommand."""
    parser = subparsers.add_parser("inspect", help="list an FMU's variables and capabilities")
    parser.add_argument("fmu", help="the .fmu file")
    parser.add_argument("--relative-to", metavar="DIR", type=Path, default=None,
                        help="write the pasted block's path relative to DIR, the folder of "
                             "the YAML file it goes into (default: absolute)")
    parser.set_defaults(handler=command_inspect)
