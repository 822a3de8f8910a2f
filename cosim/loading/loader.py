"""Loading a diagram from YAML, with ``--set`` overrides, into a ``Diagram``.

The format (see README):

    simulation: {t_end: 20, step: 0.001, solver: cosim}
    blocks:
      plant: {type: two_link_arm, m1: 1.0}
      controller: {type: gain, k: 2.0, sample_time: 0.01}   # master options beside params
      ...
    connections:
      - [actuator.y, plant.tau]            # or {from: actuator.y, to: plant.tau}
    record: [plant.q, estimator.p_hat]     # optional; default: every output
    metrics: {rms_error: {signal: reference.qbar, op: rms}}
    plots:   {tracking: {signals: [reference.qbar], ylabel: "error (rad)"}}

Every error carries the file and the line of the value it is about.
"""
from __future__ import annotations

import copy
import os
import re
from pathlib import Path
from typing import Any, Mapping

from cosim.core.block_options import (
    OPTION_NAMES,
    block_kind,
    check_options,
    options_from_entry,
)
from cosim.core.diagram import BLOCK_NAME, Diagram, resolve_output
from cosim.core.signals import parse_signal
from cosim.core.errors import (
    BlockOptionError,
    CosimError,
    DiagramError,
    ParameterError,
    SettingError,
)
from cosim.core.settings import SimulationSettings
from cosim.loading.library import block_factories, library_types, reserved_types
from cosim.loading.subsystems import (
    SUBSYSTEM_KEYS,
    FlatBlock,
    FlatConnection,
    Scope,
    flatten,
    resolve,
)
from cosim.loading.sizes import Rebuild, infer_sizes
from cosim.loading.user_library import with_diagram_libraries
from cosim.core.signals import parse_signal
from cosim.core.scaling import add_scaled
from cosim.core.units import UnitError, set_units
from cosim.loading.yamlsource import LineMap, load_yaml, parse_yaml, read_value
from cosim.output.metrics import check_metrics
from cosim.output.plots import check_plots

SECTIONS = ("title", "description", "library", "simulation", "blocks", "connections",
            "record", "metrics", "plots")

def load_diagram(path: str | Path, overrides: Mapping[str, Any] | None = None) -> Diagram:
    """Load a diagram file (YAML, or an .ssp system of FMUs) and apply ``overrides``
    (``{"vsc.phi": 10}``; values or strings)."""
    if Path(path).suffix.lower() == ".ssp":
        return load_ssp(path, overrides)
    data, lines = load_yaml(path)
    return build_diagram(data, lines, Path(path).parent, overrides)


def load_ssp(path: str | Path, overrides: Mapping[str, Any] | None = None) -> Diagram:
    """An SSP file as a diagram of FMU blocks (``cosim.ssp.description``); ``overrides``
    as for YAML (the blocks are named after the SSP's components)."""
    from cosim.ssp.description import read_ssp

    coupling = dict(overrides or {}).get("simulation.coupling")
    data = read_ssp(path, coupling=str(coupling) if coupling is not None else None)
    return build_diagram(data, LineMap(str(path), {}), Path(path).parent, overrides)


def diagram_from_text(text: str, file: str = "<text>",
                      overrides: Mapping[str, Any] | None = None,
                      base_dir: str | Path = ".") -> Diagram:
    """Build a diagram from YAML text (for notebooks and tests)."""
    data, lines = parse_yaml(text, file)
    return build_diagram(data, lines, Path(base_dir), overrides)


def parse_override(text: str) -> tuple[str, Any]:
    """``PATH=VALUE`` from the command line; VALUE is read as YAML (number, list, word)."""
    if "=" not in text:
        raise DiagramError(f"--set expects PATH=VALUE, got '{text}'")
    path, raw = text.split("=", 1)
    return path.strip(), read_value(raw)


def split_path(path: str) -> list[str]:
    """The keys of a ``--set`` path: split at dots, except inside double quotes, which
    hold a name with dots of its own (an FMU variable):
    ``plant.parameters."plant.m1"`` -> plant, parameters, plant.m1."""
    parts, current, quoted = [], "", False
    for character in path:
        if character == '"':
            quoted = not quoted
        elif character == "." and not quoted:
            parts.append(current)
            current = ""
        else:
            current += character
    if quoted:
        raise DiagramError(f"--set {path}: a double quote is not closed")
    return parts + [current]


def apply_overrides(data: dict, overrides: Mapping[str, Any], file: str) -> dict:
    """Return a copy of ``data`` with each ``section.key`` or ``block.param`` replaced."""
    data = copy.deepcopy(data)
    for path, value in overrides.items():
        if isinstance(value, str):
            _, value = parse_override(f"{path}={value}")
        parts = split_path(path)
        if len(parts) < 2 or not all(parts):
            raise DiagramError(f"--set {path}: expected <block>.<param> or simulation.<key>",
                               file=file)
        head, keys = parts[0], parts[1:]
        if head in ("simulation", "metrics", "plots"):
            target = data.setdefault(head, {})
        else:
            blocks = data.get("blocks") or {}
            if head not in blocks:
                raise DiagramError(f"--set {path}: no block '{head}' "
                                   f"(blocks: {', '.join(blocks)})", file=file)
            target = blocks[head]
            if isinstance(target, dict) and target.get("type") == "subsystem" \
                    and keys[0] not in SUBSYSTEM_KEYS and len(keys) >= 2:
                # --set ctrl.pid.kp=3: an inner parameter, as the subsystem's parameters:
                target.setdefault("parameters", {})[".".join(keys)] = value
                continue
        for key in keys[:-1]:
            target = target.setdefault(key, {})
            if not isinstance(target, dict):
                raise DiagramError(f"--set {path}: '{key}' is not a mapping", file=file)
        target[keys[-1]] = value
    return data


def build_diagram(data: Any, lines: LineMap, base_dir: Path,
                  overrides: Mapping[str, Any] | None = None) -> Diagram:
    """Turn parsed YAML into a checked ``Diagram``."""
    file = lines.file
    if not isinstance(data, dict):
        raise DiagramError("a diagram must be a mapping with 'blocks' and 'connections'",
                           file=file, line=1)
    for key in data:
        if key not in SECTIONS:
            raise DiagramError(f"unknown section '{key}' (expected: {', '.join(SECTIONS)})",
                               file=file, line=lines.key_line(key))
    check_text_sections(data, lines)
    if overrides:
        data = apply_overrides(data, overrides, file)
    diagram = Diagram(file=file, title=str(data.get("title", "")), drawer=_diagram_svg)
    diagram.settings = _settings(data.get("simulation"), lines, overrides or {})
    types = reserved_types(with_diagram_libraries(
        library_types(), data.get("library"), file,
        lambda i: lines.line("library", *(() if i is None else (i,))), base_dir),
        file, lines.line("library"))
    scope = _flat_scope(data, lines, base_dir, types)
    rebuilders = _add_blocks(diagram, scope.blocks)
    _add_connections(diagram, scope.connections)
    infer_sizes(diagram, rebuilders)
    diagram.aliases, diagram.subsystems = scope.aliases(), scope.subsystem_ports()
    data = _with_aliases(data, scope, lines)
    diagram.record = _record(data.get("record"), lines)
    try:
        _check_flat_connections(diagram, scope)
        diagram.check()
        _check_record(diagram, lines)
        diagram.metrics = check_metrics(data.get("metrics") or {}, diagram)
        diagram.plots = check_plots(data.get("plots") or {}, diagram)
    except CosimError as error:
        _relocate(error, scope)
        section = next((k for k in ("metrics", "plots") if k in str(error.message)), None)
        raise error.located(file, lines.line(section) if section else None)
    return diagram


def _flat_scope(data: dict, lines: LineMap, base_dir: Path, types: dict) -> Scope:
    """The diagram's blocks and connections with every subsystem flattened."""
    file = lines.file
    entries = data.get("blocks")
    if not isinstance(entries, dict) or not entries:
        raise DiagramError("'blocks' must be a mapping of block names to their type and "
                           "parameters", file=file, line=lines.line("blocks"))
    connections = data.get("connections")
    if connections is not None and not isinstance(connections, list):
        raise DiagramError("'connections' must be a list of [from, to] pairs",
                           file=file, line=lines.line("connections"))
    top = Path(file)
    return flatten(entries, connections, lines, base_dir, types,
                   files=(top.resolve(),) if top.is_file() else ())


def _with_aliases(data: dict, scope: Scope, lines: LineMap) -> dict:
    """``record``, ``metrics`` and ``plots`` with the subsystems' output aliases replaced
    by the inner outputs they name (``ctrl1.u`` -> ``ctrl1.sat.y``)."""
    if not scope.outputs:
        return data
    data = copy.deepcopy(data)

    def inner(text: Any, *path: Any) -> Any:
        if not isinstance(text, str):
            return text
        try:
            return resolve(scope, text, "", lines.file, lines.line(*path))
        except CosimError:
            return text                     # left for the usual check and its message
    if isinstance(data.get("record"), list):
        data["record"] = [inner(s, "record", i) for i, s in enumerate(data["record"])]
    for name, spec in (data.get("metrics") or {}).items():
        if isinstance(spec, dict) and "signal" in spec:
            spec["signal"] = inner(spec["signal"], "metrics", name)
    for name, spec in (data.get("plots") or {}).items():
        for key in ("signals", "x", "y"):
            if isinstance(spec, dict) and key in spec:
                value = spec[key]
                spec[key] = [inner(v, "plots", name) for v in value] \
                    if isinstance(value, list) else inner(value, "plots", name)
    return data


def _settings(values: Any, lines: LineMap, overrides: Mapping[str, Any]) -> SimulationSettings:
    try:
        return SimulationSettings.from_dict(values)
    except SettingError as error:
        if f"simulation.{error.key}" in overrides:      # the value came from --set, not a line
            error.message = f"--set simulation.{error.key}: {error.message}"
            raise error.located(lines.file, None)
        raise error.located(lines.file, lines.line("simulation", error.key))
    except CosimError as error:
        raise error.located(lines.file, lines.line("simulation"))


def _add_blocks(diagram: Diagram, flat: list[FlatBlock]) -> dict[str, Rebuild]:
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


def _add_connections(diagram: Diagram, connections: list[FlatConnection]) -> None:
    for connection in connections:
        if connection.scale is not None:
            add_scaled(diagram, connection.source, connection.target, connection.scale,
                       connection.line, connection.file)
            continue
        try:
            diagram.connect(connection.source, connection.target, line=connection.line)
        except CosimError as error:
            error.file = connection.file
            raise error


def _check_flat_connections(diagram: Diagram, scope: Scope) -> None:
    """Every connection names blocks and ports that exist: checked here, where the file and
    line of a connection inside a subsystem are known."""
    for connection in scope.connections:
        if connection.file == diagram.file:
            continue                       # Diagram.check names the file and line itself
        where = dict(file=connection.file, line=connection.line)
        try:
            resolve_output(diagram, connection.source)
        except CosimError as error:
            raise error.located(**where)
        target = parse_signal(connection.target)
        block = diagram.blocks.get(target.block)
        if block is None or block.input_index(target.port) is None:
            raise DiagramError(f"connection {connection.source} -> {connection.target}: "
                               + (f"unknown block '{target.block}'" if block is None else
                                  f"block '{target.block}' has no input '{target.port}' "
                                  f"(inputs: {', '.join(p.name for p in block.input_ports)})"),
                               **where)


def _relocate(error: CosimError, scope: Scope) -> None:
    """Point an error of Diagram.check about a connection or input inside a subsystem at
    the subsystem's file and line (Diagram.check knows the top file only)."""
    message = str(error.message)
    named = [c for c in scope.connections if f"{c.target} " in message + " "]
    named.sort(key=lambda c: c.line != error.line)          # the one Diagram.check meant
    for connection in named:
        if connection.file != error.file:
            error.file, error.line = connection.file, connection.line
            return
    for (subsystem, port), refs in scope.inputs.items():
        if any(f"input {ref} is not connected" in message for ref in refs):
            error.message = f"input {subsystem}.{port} of subsystem '{subsystem}' is not " \
                            f"connected (it feeds {', '.join(map(str, refs))})"
            error.file, error.line = scope.alias_lines[(subsystem, port)]
            return
    for item in scope.blocks:
        if f"input {item.name}." in message and item.lines.file != error.file:
            error.file, error.line = item.lines.file, item.lines.key_line("blocks", item.key)
            return


def _check_record(diagram: Diagram, lines: LineMap) -> None:
    """Every recorded signal names an output (the error has the line of the entry)."""
    for i, signal in enumerate(diagram.record or []):
        try:
            resolve_output(diagram, signal)
        except CosimError as error:
            error.message = f"record: {error.message}"
            raise error.located(lines.file, lines.line("record", i))


def _record(entries: Any, lines: LineMap) -> list[str] | None:
    if entries is None:
        return None
    if not isinstance(entries, list) or not all(isinstance(e, str) for e in entries):
        raise DiagramError("'record' must be a list of signals like plant.q",
                           file=lines.file, line=lines.line("record"))
    return entries


#: characters XML 1.0 cannot hold (not even escaped), which a title or description would
#: carry into an exported modelDescription.xml or .ssd (and a terminal would obey: ESC)
NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f\ud800-\udfff\ufffe\uffff]")


def check_text_sections(data: dict, lines: LineMap) -> None:
    """``title`` and ``description``: text without control characters (tabs and line
    breaks allowed), so an export always writes well-formed XML."""
    for key in ("title", "description"):
        text = data.get(key)
        found = NOT_XML.search(text) if isinstance(text, str) else None
        if found:
            raise DiagramError(f"{key}: holds the control character {found.group()!r} at "
                               f"position {found.start()}; a {key} is plain text",
                               file=lines.file, line=lines.line(key))
def _diagram_svg(diagram: Diagram) -> str:
    """The diagram drawn as SVG (``cosim.output.drawing``: matplotlib and networkx, imported
    only when a notebook asks for the picture)."""
    from cosim.output.drawing import diagram_svg
    return diagram_svg(diagram)
