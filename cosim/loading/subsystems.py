"""Subsystems: a diagram inside a diagram, flattened before any engine or export sees it.

A block entry ``type: subsystem`` holds a diagram, from a file (``diagram:
controller.yaml``, relative to the YAML's folder; its ``simulation:``, ``record:``,
``metrics:`` and ``plots:`` are ignored) or inline (``blocks:`` and ``connections:``), and

- ``inputs: {e: pid.u}``: the subsystem's input ports, each feeding one inner input (or a
  list of them); those inner inputs are left open inside;
- ``outputs: {u: sat.y}``: its output ports, each an inner output (or a slice of one);
- ``parameters: {pid.kp: 3.0}``: inner parameters overridden by dotted keys (through nested
  subsystems: ``inner.pid.kp``);
- ``library:``: Python files or modules of block types for the blocks inside.

The flat diagram names each inner block by its path, ``ctrl1.pid`` (results
``ctrl1.pid.y[0]``), and the subsystem's ports are aliases of the inner ports they map:
``ctrl1.u`` in connections, ``record:``, ``metrics:`` and ``plots:`` means ``ctrl1.sat.y``.
Subsystems nest to any depth (a file that includes itself is an error). Every error names
the block's path and the file and line it comes from.
"""
from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim.core.diagram import BLOCK_NAME
from cosim.core.errors import CosimError, DiagramError
from cosim.core.signals import SignalRef, parse_signal
from cosim.loading.user_library import BlockType, with_diagram_libraries
from cosim.loading.yamlsource import LineMap, load_yaml

#: the keys of a subsystem entry
SUBSYSTEM_KEYS = ("type", "diagram", "blocks", "connections", "inputs", "outputs",
                  "parameters", "library")


class ScopedLines:
    """The lines of a part of a YAML document as if it were a document of its own (an
    inline subsystem's ``blocks:`` at ``("blocks", "ctrl", "blocks")``)."""

    def __init__(self, lines: LineMap | "ScopedLines", prefix: tuple):
        self.base, self.prefix, self.file = lines, tuple(prefix), lines.file

    def line(self, *path: Any) -> int | None:
        return self.base.line(*self.prefix, *path)

    def key_line(self, *path: Any) -> int | None:
        return self.base.key_line(*self.prefix, *path)


@dataclass
class FlatBlock:
    """One block of the flat diagram: its path name, entry, and where it was written."""

    name: str
    entry: dict
    lines: Any                       # LineMap or ScopedLines of its document
    key: Any                         # its name in that document (lines.line("blocks", key))
    base_dir: Path
    types: dict[str, BlockType]
    #: parameters set by an enclosing subsystem's ``parameters:``: name -> (file, line)
    overridden: dict[str, tuple[str, int | None]] = field(default_factory=dict)


@dataclass
class FlatConnection:
    source: str
    target: str
    file: str
    line: int | None
    #: a connection's ``scale:`` (the loader puts a gain of that value between the ends)
    scale: Any = None


@dataclass
class Scope:
    """A flattened diagram: blocks, connections, and the aliases of its subsystems' ports."""

    blocks: list[FlatBlock] = field(default_factory=list)
    connections: list[FlatConnection] = field(default_factory=list)
    outputs: dict[tuple[str, str], SignalRef] = field(default_factory=dict)
    inputs: dict[tuple[str, str], list[SignalRef]] = field(default_factory=dict)
    #: where each alias is defined: (subsystem, port) -> (file, line)
    alias_lines: dict[tuple[str, str], tuple[str, int | None]] = field(default_factory=dict)
    #: the path of every subsystem, outer ones first
    subsystems: list[str] = field(default_factory=list)

    def subsystem_ports(self) -> dict[str, dict[str, Any]]:
        """Each subsystem's ports: {path: {"inputs": {port: [inner inputs]}, "outputs":
        {port: inner output}}} (signal names of the flat diagram)."""
        ports: dict[str, dict[str, Any]] = {p: {"inputs": {}, "outputs": {}}
                                            for p in self.subsystems}
        for (path, port), refs in self.inputs.items():
            ports[path]["inputs"][port] = [str(r) for r in refs]
        for (path, port), ref in self.outputs.items():
            ports[path]["outputs"][port] = str(ref)
        return ports

    def aliases(self) -> dict[str, str]:
        """Each subsystem port as a signal of the flat diagram: an output's inner output,
        an input's the output connected to (the first of) the inner inputs it feeds."""
        fed = {c.target: c.source for c in self.connections}
        aliases = {f"{path}.{port}": str(ref) for (path, port), ref in self.outputs.items()}
        for (path, port), refs in self.inputs.items():
            if refs and str(refs[0]) in fed:
                aliases[f"{path}.{port}"] = fed[str(refs[0])]
        return aliases


def flatten(blocks: dict, connections: Any, lines, base_dir: Path,
            types: dict[str, BlockType], prefix: str = "",
            files: tuple[Path, ...] = ()) -> Scope:
    """The flat blocks and connections of one diagram's ``blocks`` and ``connections``
    (already checked to be a mapping and a list), its names prefixed with ``prefix``."""
    scope = Scope()
    for name, entry in blocks.items():
        qualified = f"{prefix}{name}"
        line = lines.key_line("blocks", name)
        if not isinstance(name, str) or not BLOCK_NAME.fullmatch(name):
            raise DiagramError(f"block name {name!r}: a block name is letters, digits, '_' "
                               f"and '-', starting with a letter or '_' (it is the first part "
                               f"of a signal name like block.port[0])", file=lines.file,
                               line=line)
        if not isinstance(entry, dict) or "type" not in entry:
            raise DiagramError(f"block '{qualified}': expected a mapping with a 'type'",
                               file=lines.file, line=line)
        if isinstance(entry, dict) and entry.get("type") == "subsystem":
            inner = _subsystem(qualified, entry, lines, name, base_dir, types, files)
            scope.subsystems += [qualified] + inner.subsystems
            scope.blocks += inner.blocks
            scope.connections += inner.connections
            scope.outputs.update(inner.outputs)
            scope.inputs.update(inner.inputs)
            scope.alias_lines.update(inner.alias_lines)
        else:
            scope.blocks.append(FlatBlock(qualified, entry, lines, name, base_dir, types))
    for i, connection in enumerate(connections or []):
        line = lines.line("connections", i)
        pair = _pair(connection, lines.file, line)
        sources = [resolve(scope, pair[0], prefix, lines.file, line)]
        targets = resolve_inputs(scope, pair[1], prefix, lines.file, line)
        scope.connections += [FlatConnection(sources[0], t, lines.file, line, pair[2])
                              for t in targets]
    return scope


def _pair(entry: Any, file: str, line: int | None) -> tuple[Any, Any, Any]:
    """(from, to, scale or None) of one connection entry."""
    if isinstance(entry, dict) and set(entry) in ({"from", "to"}, {"from", "to", "scale"}):
        return entry["from"], entry["to"], entry.get("scale")
    if isinstance(entry, list) and len(entry) == 2:
        return entry[0], entry[1], None
    raise DiagramError(f"connection {entry!r}: expected [from, to] or "
                       f"{{from: ..., to: ..., scale: ...}}", file=file, line=line)


def _ref(text: Any, prefix: str, file: str, line: int | None) -> SignalRef:
    try:
        ref = parse_signal(text)
    except CosimError as error:
        raise error.located(file, line)
    return SignalRef(prefix + ref.block, ref.port, ref.start, ref.stop)


def resolve(scope: Scope, text: Any, prefix: str, file: str, line: int | None) -> str:
    """An output signal of this scope with its names prefixed and a subsystem's output
    alias replaced by the inner output it maps (slices composed)."""
    ref = _ref(text, prefix, file, line)
    target = scope.outputs.get((ref.block, ref.port))
    if target is None:
        return str(ref)
    if ref.start is None:
        return str(target)
    offset = target.start or 0
    if target.start is not None and offset + ref.stop > target.stop:
        raise DiagramError(f"signal '{text}' is out of range: {ref.block}.{ref.port} is "
                           f"{target} ({target.stop - target.start} element(s))",
                           file=file, line=line)
    return str(SignalRef(target.block, target.port, offset + ref.start, offset + ref.stop))


def resolve_inputs(scope: Scope, text: Any, prefix: str, file: str,
                   line: int | None) -> list[str]:
    """An input port of this scope (names prefixed), or the inner inputs a subsystem's
    input alias feeds."""
    ref = _ref(text, prefix, file, line)
    targets = scope.inputs.get((ref.block, ref.port))
    if targets is None:
        return [str(ref)]
    if ref.is_slice:
        raise DiagramError(f"connection target '{text}' must be a whole input port",
                           file=file, line=line)
    return [str(t) for t in targets]


def _subsystem(qualified: str, entry: dict, lines, key: str, base_dir: Path,
               types: dict[str, BlockType], files: tuple[Path, ...]) -> Scope:
    """The flat scope of one subsystem entry, with its ports as aliases."""
    file, line = lines.file, lines.key_line("blocks", key)

    def fail(problem: str, *path: Any) -> DiagramError:
        where = lines.line("blocks", key, *path) if path else line
        return DiagramError(f"subsystem '{qualified}': {problem}", file=file, line=where)

    unknown = [k for k in entry if k not in SUBSYSTEM_KEYS]
    if unknown:
        raise fail(f"unknown key '{unknown[0]}' (expected: {', '.join(SUBSYSTEM_KEYS[1:])})",
                   unknown[0])
    if ("diagram" in entry) == ("blocks" in entry):
        raise fail("needs 'diagram' (a YAML file) or inline 'blocks' (and 'connections'), "
                   "one of them")
    if "diagram" in entry:
        inner, inner_lines, inner_dir, inner_files = _inner_file(entry["diagram"], base_dir,
                                                                 files, fail)
        library, library_lines = inner.get("library"), inner_lines
    else:
        inner, inner_lines = entry, ScopedLines(lines, ("blocks", key))
        inner_dir, inner_files = base_dir, files
        library, library_lines = None, None
    blocks = inner.get("blocks")
    if not isinstance(blocks, dict) or not blocks:
        raise DiagramError(f"subsystem '{qualified}': 'blocks' must be a mapping of block "
                           f"names to their type and parameters", file=inner_lines.file,
                           line=inner_lines.line("blocks"))
    connections = inner.get("connections")
    if connections is not None and not isinstance(connections, list):
        raise DiagramError(f"subsystem '{qualified}': 'connections' must be a list of "
                           f"[from, to] pairs", file=inner_lines.file,
                           line=inner_lines.line("connections"))
    sources = [(entry.get("library"), lines, ("blocks", key, "library"), base_dir)]
    if library is not None:
        sources.append((library, library_lines, ("library",), inner_dir))
    inner_types = types
    for listed, listed_lines, path, folder in sources:
        if listed is not None:
            inner_types = with_diagram_libraries(
                inner_types, listed, listed_lines.file,
                lambda i, sl=listed_lines, p=path: sl.line(*p, *(() if i is None else (i,))),
                folder)
    blocks, overridden = _with_parameters(qualified, copy.deepcopy(blocks),
                                          entry.get("parameters"), lines, key, fail)
    scope = flatten(blocks, connections, inner_lines, inner_dir, inner_types,
                    qualified + ".", inner_files)
    for block in scope.blocks:
        for (name, parameter), origin in overridden.items():
            if block.name == name:
                block.overridden[parameter] = origin
    _ports(qualified, entry, scope, lines, key, fail)
    return scope


def _inner_file(path: Any, base_dir: Path, files: tuple[Path, ...], fail):
    if not isinstance(path, str) or not path:
        raise fail("'diagram' must be the path of a YAML file", "diagram")
    full = Path(os.path.normpath(base_dir / path))
    if full.resolve() in files:
        raise fail(f"'{path}' includes itself (through {' -> '.join(f.name for f in files)})",
                   "diagram")
    try:
        data, inner_lines = load_yaml(full)
    except CosimError as error:
        raise fail(f"diagram '{path}': {error}", "diagram") from None
    if not isinstance(data, dict):
        raise fail(f"'{path}' is not a diagram (a mapping with 'blocks')", "diagram")
    return data, inner_lines, full.parent, files + (full.resolve(),)


def _with_parameters(qualified: str, blocks: dict, parameters: Any, lines, key: str, fail
                     ) -> tuple[dict, dict]:
    """The inner blocks with a subsystem's dotted ``parameters:`` applied, and where each
    came from: {(inner path, parameter): (file, line)}."""
    if parameters is None:
        return blocks, {}
    if not isinstance(parameters, dict):
        raise fail("'parameters' must map dotted names (pid.kp) to values", "parameters")
    overridden = {}
    for dotted, value in parameters.items():
        parts = str(dotted).split(".")
        where = (lines.file, lines.line("blocks", key, "parameters", dotted))
        if len(parts) < 2 or not all(parts):
            raise fail(f"parameters: '{dotted}' must be <block>.<parameter>", "parameters",
                       dotted)
        inner = blocks.get(parts[0])
        if not isinstance(inner, dict):
            raise fail(f"parameters: '{dotted}': no block '{parts[0]}' inside (blocks: "
                       f"{', '.join(map(str, blocks))})", "parameters", dotted)
        if inner.get("type") == "subsystem" and len(parts) > 2:
            inner.setdefault("parameters", {})[".".join(parts[1:])] = value
            overridden[(f"{qualified}.{'.'.join(parts[:-1])}", parts[-1])] = where
        else:
            inner[".".join(parts[1:])] = value
            overridden[(f"{qualified}.{parts[0]}", ".".join(parts[1:]))] = where
    return blocks, overridden


def _ports(qualified: str, entry: dict, scope: Scope, lines, key: str, fail) -> None:
    """The subsystem's ``inputs:`` and ``outputs:`` as aliases in ``scope``."""
    names = {b.name for b in scope.blocks}
    prefix = qualified + "."
    for section in ("inputs", "outputs"):
        mapping = entry.get(section) or {}
        if not isinstance(mapping, dict):
            raise fail(f"'{section}' must map the subsystem's port names to inner ports",
                       section)
        for port, inner in mapping.items():
            line = lines.line("blocks", key, section, port)
            if not isinstance(port, str) or not port.isidentifier():
                raise fail(f"{section}: port name {port!r} must be a name like u or e",
                           section, port)
            targets = inner if isinstance(inner, list) and section == "inputs" else [inner]
            resolved = []
            for target in targets:
                text = (resolve(scope, target, prefix, lines.file, line) if section == "outputs"
                        else None)
                refs = [parse_signal(text)] if text else [
                    parse_signal(t) for t in resolve_inputs(scope, target, prefix,
                                                            lines.file, line)]
                for ref in refs:
                    if ref.block not in names:
                        raise fail(f"{section}: {port}: '{target}' names no block inside "
                                   f"(blocks: {', '.join(n[len(prefix):] for n in names)})",
                                   section, port)
                resolved += refs
            scope.alias_lines[(qualified, port)] = (lines.file, line)
            if section == "outputs":
                scope.outputs[(qualified, port)] = resolved[0]
            else:
                scope.inputs[(qualified, port)] = resolved
