"""A diagram's block entries built into blocks: each entry's parameters (a discrete
block's own ``sample_time``, the step defaults of ``step_defaults``), its ``units:``, the
master's options beside its parameters, ``type: ssp`` expanded into the system's blocks;
every error with the file and line of the entry (or of the subsystem parameter that set
it). ``add_blocks`` is what ``cosim.loading.loader.build_diagram`` calls."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from cosim.core.block_options import (
    OPTION_NAMES,
    block_kind,
    check_options,
    options_from_entry,
)
from cosim.core.diagram import Diagram
from cosim.core.errors import BlockOptionError, CosimError, DiagramError, ParameterError
from cosim.core.units import UnitError, set_units
from cosim.loading.library import block_factories
from cosim.loading.sizes import Rebuild
from cosim.loading.subsystems import FlatBlock
from cosim.loading.yamlsource import LineMap


def add_blocks(diagram: Diagram, flat: list[FlatBlock]) -> dict[str, Rebuild]:
    """Build each block of the flat diagram; errors carry the file and line it came from
    (a parameter set by a subsystem's ``parameters:``, that line). Returns how to build
    again, with a ``size``, each block whose entry leaves its size open."""
    factories: dict[int, dict] = {}
    rebuilders: dict[str, Rebuild] = {}
    for item in flat:
        lines, name, entry = item.lines, item.name, item.entry
        file, line = lines.file, lines.key_line("blocks", item.key)
        library = factories.setdefault(id(item.types), block_factories(item.types))
        kind = entry["type"]
        # a discrete block declares sample_time (and sample_offset) as parameters of its
        # own: then they are its parameters, not the master's options
        declared = item.types[kind].cls if kind in item.types else None
        own = {n for n in OPTION_NAMES if declared is not None and declared.param_spec(n)}
        params = {k: v for k, v in entry.items()
                  if k not in ("type", "units") and (k not in OPTION_NAMES or k in own)}
        if getattr(declared, "sample_time_default", None) == "step" \
                and "sample_time" not in params:
            params["sample_time"] = diagram.settings.step     # acts at communication points
        for step_parameter in getattr(declared, "step_defaults", ()):
            params.setdefault(step_parameter, diagram.settings.step)   # (s) the diagram's
        if kind == "ssp":
            _add_ssp_system(diagram, name, params, item.base_dir, library, lines, item.key)
            continue
        if kind not in library:
            raise DiagramError(f"block '{name}': unknown block type '{kind}' (known: "
                               f"{', '.join(sorted(library))}, subsystem)",
                               file=file, line=lines.line("blocks", item.key, "type"))
        try:
            block = library[kind](str(name), params, item.base_dir)
        except ParameterError as error:
            origin = item.overridden.get(error.parameter)
            if origin is not None:
                raise error.located(*origin)
            where = error.parameter if error.parameter in params else None
            raise error.located(file, lines.line("blocks", item.key, where) if where else line)
        except CosimError as error:
            raise error.located(file, line)
        _insert(diagram, block, file, line)
        block.source_line = line
        _add_options(diagram, block, {k: v for k, v in entry.items() if k not in own},
                     lines, item.key)
        _add_units(block, entry, lines, item.key)
        if "size" not in params and declared is not None and declared.param_spec("size"):
            rebuilders[str(name)] = _rebuilder(library[kind], str(name), params, item,
                                               entry, line)
    return rebuilders


def _rebuilder(factory, name: str, params: dict, item: FlatBlock, entry: dict,
               line: int | None) -> Rebuild:
    """Builds the block again with a ``size`` (cosim.loading.sizes)."""
    def rebuild(size: int):
        block = factory(name, {**params, "size": size}, item.base_dir)
        block.source_line = line
        _add_units(block, entry, item.lines, item.key)
        return block
    return rebuild


def _insert(diagram: Diagram, block, file: str, line: int | None) -> None:
    """Add a block; one inside a subsystem has a dotted path name (``ctrl.pid``), which
    Diagram.add (for names written in a diagram) refuses."""
    if "." not in block.name:
        diagram.add(block)
        return
    if block.name in diagram.blocks:
        raise DiagramError(f"block '{block.name}' is defined twice", file=file, line=line)
    diagram.blocks[block.name] = block


def _add_units(block, entry: dict, lines: LineMap, key: Any) -> None:
    """A block entry's ``units: {port: unit}`` given to its ports (cosim.core.units)."""
    if "units" not in entry:
        return
    where = lines.line("blocks", key, "units")
    if not isinstance(entry["units"], dict):
        raise UnitError(f"block '{block.name}': units: expected a mapping of port names to "
                        f"units, like {{y: rad/s}}", file=lines.file, line=where)
    try:
        set_units(block, entry["units"])
    except UnitError as error:
        raise error.located(lines.file, where)


def _add_ssp_system(diagram: Diagram, name: str, params: dict[str, Any], base_dir: Path,
                    library: dict, lines, key: str) -> None:
    """A ``type: ssp`` block: the system's blocks ``<name>__<component>``, their
    connections, and the boundary block ``<name>`` (cosim.ssp.system_block)."""
    from cosim.ssp.description import read_ssp
    from cosim.ssp.system_block import SspSystem

    line = lines.key_line("blocks", key)
    unknown = sorted(set(params) - {"path"})
    if unknown or not isinstance(params.get("path"), str) or not params["path"]:
        problem = (f"unknown parameter '{unknown[0]}' (an ssp block has only 'path')"
                   if unknown else "needs 'path', the .ssp file")
        raise DiagramError(f"block '{name}': {problem}", file=lines.file, line=line)
    path = Path(os.path.normpath(base_dir / params["path"]))
    try:
        data = read_ssp(path, coupling=diagram.settings.coupling, boundary=name)
        ports = data["system"]
        _insert(diagram, SspSystem(name, ports["input"], ports["output"], path=str(path)),
                lines.file, line)
        for inner, entry in data["blocks"].items():
            values = {k: v for k, v in entry.items() if k != "type"}
            _insert(diagram, library[entry["type"]](inner, values, path.parent), lines.file,
                    line)
    except CosimError as error:            # the SSP's own location after the diagram's
        raise DiagramError(f"block '{name}': {error}", file=lines.file, line=line) from None
    for source, target in data["connections"]:
        diagram.connect(source, target, line=line)


def _add_options(diagram: Diagram, block, entry: dict, lines, key: str) -> None:
    """The master's options in a block entry (sample_time, ...), checked with their line."""
    given = {k: v for k, v in entry.items() if k in OPTION_NAMES}
    if not given:
        return
    try:
        options = options_from_entry(block.name, given)
        check_options(block.name, options, block_kind(block), diagram.settings.step,
                      diagram.settings.coupling, diagram.settings.solver)
    except BlockOptionError as error:
        raise error.located(lines.file, lines.line("blocks", key, error.option))
    diagram.options[block.name] = options
    if options.sampled and hasattr(block, "sample_at"):   # a CS FMU samples itself
        block.sample_at(options.sample_time, options.sample_offset)
