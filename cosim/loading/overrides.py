"""``--set`` overrides of a diagram's YAML: ``PATH=VALUE`` read as YAML, the path split at
dots (a double-quoted key may hold dots of its own), each value put into a copy of the
parsed data (a subsystem's inner parameter into its ``parameters:``)."""
from __future__ import annotations

import copy
from typing import Any, Mapping

from cosim.core.errors import DiagramError
from cosim.loading.subsystems import SUBSYSTEM_KEYS
from cosim.loading.yamlsource import read_value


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
