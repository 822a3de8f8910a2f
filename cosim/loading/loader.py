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
from pathlib import Path
from typing import Any, Mapping

from cosim.core.block_options import (
    OPTION_NAMES,
    block_kind,
    check_options,
    options_from_entry,
)
from cosim.core.diagram import BLOCK_NAME, Diagram, resolve_output
from cosim.core.errors import (
    BlockOptionError,
    CosimError,
    DiagramError,
    ParameterError,
    SettingError,
)
from cosim.core.settings import SimulationSettings
from cosim.loading.library import block_factories
from cosim.loading.yamlsource import LineMap, load_yaml, parse_yaml, read_value
from cosim.output.metrics import check_metrics
from cosim.output.plots import check_plots

SECTIONS = ("title", "description", "simulation", "blocks", "connections", "record",
            "metrics", "plots")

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
    if overrides:
        data = apply_overrides(data, overrides, file)
    diagram = Diagram(file=file, title=str(data.get("title", "")), drawer=_diagram_svg)
    diagram.settings = _settings(data.get("simulation"), lines, overrides or {})
    _add_blocks(diagram, data.get("blocks"), lines, base_dir)
    _add_connections(diagram, data.get("connections"), lines)
    diagram.record = _record(data.get("record"), lines)
    try:
        diagram.check()
        _check_record(diagram, lines)
        diagram.metrics = check_metrics(data.get("metrics") or {}, diagram)
        diagram.plots = check_plots(data.get("plots") or {}, diagram)
    except CosimError as error:
        section = next((k for k in ("metrics", "plots") if k in str(error.message)), None)
        raise error.located(file, lines.line(section) if section else None)
    return diagram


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


def _add_blocks(diagram: Diagram, entries: Any, lines: LineMap, base_dir: Path) -> None:
    file = lines.file
    if not isinstance(entries, dict) or not entries:
        raise DiagramError("'blocks' must be a mapping of block names to their type and "
                           "parameters", file=file, line=lines.line("blocks"))
    library = block_factories()
    for name, entry in entries.items():
        line = lines.key_line("blocks", name)
        if not isinstance(entry, dict) or "type" not in entry:
            raise DiagramError(f"block '{name}': expected a mapping with a 'type'",
                               file=file, line=line)
        if not isinstance(name, str) or not BLOCK_NAME.fullmatch(name):
            raise DiagramError(f"block name {name!r}: a block name is letters, digits, '_' "
                               f"and '-', starting with a letter or '_' (it is the first part "
                               f"of a signal name like block.port[0])", file=file, line=line)
        params = {k: v for k, v in entry.items() if k != "type" and k not in OPTION_NAMES}
        kind = entry["type"]
        if kind == "ssp":
            _add_ssp_system(diagram, str(name), params, base_dir, library, lines)
            continue
        if kind not in library:
            raise DiagramError(f"block '{name}': unknown block type '{kind}' (known: "
                               f"{', '.join(sorted(library))})",
                               file=file, line=lines.line("blocks", name, "type"))
        try:
            block = library[kind](str(name), params, base_dir)
        except ParameterError as error:
            where = error.parameter if error.parameter in params else None
            raise error.located(file, lines.line("blocks", name, where) if where else line)
        except CosimError as error:
            raise error.located(file, line)
        diagram.add(block)
        block.source_line = line
        _add_options(diagram, block, entry, lines)


def _add_ssp_system(diagram: Diagram, name: str, params: dict[str, Any], base_dir: Path,
                    library: dict, lines: LineMap) -> None:
    """A ``type: ssp`` block: the system's blocks ``<name>__<component>``, their
    connections, and the boundary block ``<name>`` (cosim.ssp.system_block)."""
    from cosim.ssp.description import read_ssp
    from cosim.ssp.system_block import SspSystem

    line = lines.key_line("blocks", name)
    unknown = sorted(set(params) - {"path"})
    if unknown or not isinstance(params.get("path"), str) or not params["path"]:
        problem = (f"unknown parameter '{unknown[0]}' (an ssp block has only 'path')"
                   if unknown else "needs 'path', the .ssp file")
        raise DiagramError(f"block '{name}': {problem}", file=lines.file, line=line)
    path = Path(os.path.normpath(base_dir / params["path"]))
    try:
        data = read_ssp(path, coupling=diagram.settings.coupling, boundary=name)
        ports = data["system"]
        diagram.add(SspSystem(name, ports["input"], ports["output"], path=str(path)))
        for inner, entry in data["blocks"].items():
            values = {k: v for k, v in entry.items() if k != "type"}
            diagram.add(library[entry["type"]](inner, values, path.parent))
    except CosimError as error:            # the SSP's own location after the diagram's
        raise DiagramError(f"block '{name}': {error}", file=lines.file, line=line) from None
    for source, target in data["connections"]:
        diagram.connect(source, target, line=line)


def _add_options(diagram: Diagram, block, entry: dict, lines: LineMap) -> None:
    """The master's options in a block entry (sample_time, ...), checked with their line."""
    given = {k: v for k, v in entry.items() if k in OPTION_NAMES}
    if not given:
        return
    try:
        options = options_from_entry(block.name, given)
        check_options(block.name, options, block_kind(block), diagram.settings.step,
                      diagram.settings.coupling, diagram.settings.solver)
    except BlockOptionError as error:
        raise error.located(lines.file, lines.line("blocks", block.name, error.option))
    diagram.options[block.name] = options


def _add_connections(diagram: Diagram, entries: Any, lines: LineMap) -> None:
    file = lines.file
    if entries is None:
        return
    if not isinstance(entries, list):
        raise DiagramError("'connections' must be a list of [from, to] pairs",
                           file=file, line=lines.line("connections"))
    for i, entry in enumerate(entries):
        line = lines.line("connections", i)
        if isinstance(entry, dict) and set(entry) == {"from", "to"}:
            source, target = entry["from"], entry["to"]
        elif isinstance(entry, list) and len(entry) == 2:
            source, target = entry
        else:
            raise DiagramError(f"connection {entry!r}: expected [from, to] or "
                               f"{{from: ..., to: ...}}", file=file, line=line)
        diagram.connect(source, target, line=line)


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


def _diagram_svg(diagram: Diagram) -> str:
    """The diagram drawn as SVG (``cosim.output.drawing``: matplotlib and networkx, imported
    only when a notebook asks for the picture)."""
    from cosim.output.drawing import diagram_svg
    return diagram_svg(diagram)
