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

Every error carries the file and the line of the value it is about. The ``--set``
overrides are ``cosim.loading.overrides`` (``parse_override``, ``split_path`` and
``apply_overrides`` are importable from here too), the block entries built into blocks
``cosim.loading.entries``.
"""
from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any, Mapping

from cosim.core.diagram import Diagram, resolve_output
from cosim.core.signals import parse_signal
from cosim.core.errors import CosimError, DiagramError, SettingError
from cosim.core.settings import SimulationSettings
from cosim.core.scaling import add_scaled
from cosim.loading.entries import add_blocks
from cosim.loading.library import library_types, reserved_types
from cosim.loading.overrides import apply_overrides, parse_override, split_path
from cosim.loading.sizes import infer_sizes
from cosim.loading.subsystems import FlatConnection, Scope, flatten, resolve
from cosim.loading.user_library import with_diagram_libraries
from cosim.loading.yamlsource import LineMap, load_yaml, parse_yaml
from cosim.output.metrics import check_metrics
from cosim.output.plots import check_plots

__all__ = ["SECTIONS", "load_diagram", "load_ssp", "diagram_from_text", "build_diagram",
           "parse_override", "split_path", "apply_overrides", "check_text_sections"]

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
    rebuilders = add_blocks(diagram, scope.blocks)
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
