"""A parsed diagram checked against the JSON schema of the format (``cosim.loading.schema``):
the first pass of ``cosim validate``, so the schema editors use and the loader cannot drift
apart. The first error (in the file's order) becomes a DiagramError with the file, the line
and one sentence in the loader's own words (block, parameter, setting, what was expected).
"""
from __future__ import annotations

from typing import Any

from cosim.core.block_options import options_from_entry
from cosim.core.errors import BlockOptionError, DiagramError, SettingError
from cosim.core.settings import REPLACED, SimulationSettings
from cosim.loading.schema import diagram_schema
from cosim.loading.yamlsource import LineMap


def schema_errors(data: Any, schema: dict[str, Any] | None = None) -> list:
    """The schema's errors of a parsed diagram, in document order of their paths."""
    import jsonschema

    schema = schema or diagram_schema()
    validator = jsonschema.Draft202012Validator(schema)
    return sorted(validator.iter_errors(data), key=lambda e: [str(p) for p in e.absolute_path])


def check_against_schema(data: Any, lines: LineMap) -> None:
    """Raise a DiagramError (file, line, one sentence) for the first error the schema finds
    in a parsed diagram (``load_yaml``'s data and lines), or return. The block types of the
    diagram's ``library:`` (files relative to the diagram's folder) are known to it."""
    schema = diagram_schema(_own_types(data, lines))
    errors = schema_errors(data, schema)
    if not errors:
        return
    located = [(_line(e, lines), e) for e in errors]
    line, error = min(located, key=lambda item: (item[0] or 0, -len(item[1].absolute_path)))
    raise DiagramError(describe(error, schema, data), file=lines.file, line=line)


def _own_types(data: Any, lines: LineMap) -> dict:
    """The classes of a diagram's ``library:`` by type (an import error is raised here)."""
    from pathlib import Path

    from cosim.loading.library import library_types, reserved_types
    from cosim.loading.user_library import with_diagram_libraries

    listed = data.get("library") if isinstance(data, dict) else None
    if not isinstance(listed, list):
        return {}
    known = library_types()
    types = reserved_types(with_diagram_libraries(
        known, listed, lines.file, lambda i: lines.line("library", *(() if i is None else (i,))),
        Path(lines.file).parent), lines.file, lines.line("library"))
    return {name: entry.cls for name, entry in types.items() if name not in known}


def _extra_keys(error) -> list[str]:
    """The keys an ``additionalProperties`` error is about."""
    allowed = error.schema.get("properties", {})
    return [k for k in error.instance if k not in allowed]


def _line(error, lines: LineMap) -> int | None:
    """The line of what the error is about (the unexpected key itself, for those)."""
    path = list(error.absolute_path)
    if error.validator == "additionalProperties" and isinstance(error.instance, dict):
        return lines.key_line(*path, _extra_keys(error)[0])
    if error.validator == "required":            # a block's missing key: the block's name
        return lines.key_line(*path)
    return lines.line(*path)


def _describe_entry(error, path: list) -> str | None:
    """A metric's or a plot's error in the loader's words (``metrics: 'm' ...``)."""
    section, name = path[0], path[1]
    if error.validator == "additionalProperties" and len(path) == 2:
        return f"{section}: '{name}' has unknown key(s) {', '.join(sorted(_extra_keys(error)))}"
    if section == "metrics":
        if error.validator == "required" or len(path) == 2:
            return f"metrics: '{name}' needs a 'signal' and an 'op'"
        if path[2] == "op":
            return (f"metrics: '{name}': op must be one of "
                    f"{', '.join(error.validator_value)}, got {error.instance!r}")
        return f"metrics: '{name}': '{path[2]}' {error.message}"
    if len(path) == 3 and path[2] == "kind":
        return f"plots: '{name}': kind must be time or xy, got {error.instance!r}"
    if error.validator == "required" and len(path) == 2:
        missing = next(k for k in error.validator_value if k not in error.instance)
        if missing == "signals":
            return f"plots: '{name}' needs a list 'signals'"
        return (f"plots: '{name}' (kind xy) needs '{missing}': a signal or a list of signals "
                f"like block.port[0]")
    return None


def describe(error, schema: dict[str, Any], data: Any) -> str:
    """One sentence in the loader's words: block, parameter, setting, what was expected."""
    path = list(error.absolute_path)
    where = ".".join(str(p) for p in path)
    if len(path) >= 2 and path[0] in ("metrics", "plots"):
        entry = _describe_entry(error, path)
        if entry is not None:
            return entry
    if error.validator == "additionalProperties" and isinstance(error.instance, dict):
        extra = _extra_keys(error)[0]
        allowed = ", ".join(error.schema.get("properties", {}))
        if not path:
            return f"unknown section '{extra}' (expected: {allowed})"
        if path == ["simulation"]:
            if extra in REPLACED:
                return f"simulation: '{extra}' was replaced: write {REPLACED[extra]}"
            return f"simulation: '{extra}' is unknown (expected one of: {allowed})"
        if len(path) == 2 and path[0] == "blocks":
            known = ", ".join(k for k, v in error.schema.get("properties", {}).items()
                              if k != "type" and not v.get("x-option"))
            return (f"block '{path[1]}': parameter '{extra}' is unknown "
                    f"(expected one of: {known or 'none'})")
        return f"{where}: unknown key '{extra}' (expected: {allowed})"
    if len(path) == 3 and path[0] == "blocks" and path[2] == "type":
        known = ", ".join(schema["$defs"]["block"]["properties"]["type"]["enum"])
        return f"block '{path[1]}': unknown block type '{error.instance}' (known: {known})"
    if error.validator == "type" and len(path) == 2 and path[0] == "blocks":
        return f"block '{path[1]}': expected a mapping with a 'type'"
    if error.validator == "required" and len(path) == 2 and path[0] == "blocks":
        missing = next(k for k in error.validator_value if k not in error.instance)
        if missing == "type":
            return f"block '{path[1]}': expected a mapping with a 'type'"
        return f"block '{path[1]}': parameter '{missing}' is missing"
    if len(path) >= 3 and path[0] == "blocks":
        block = path[1]
        entry = _block_entry(schema, data, block)
        if entry is not None and path[2] in entry["properties"]:
            spec = entry["properties"][path[2]]
            ranges = ("minimum", "exclusiveMinimum", "maximum")
            inner = [e for e in error.context or () if e.validator in ranges]
            if error.validator == "anyOf" and inner:
                error = inner[0]        # the number (or one element of a vector) out of range
            if spec.get("x-option"):
                return _option_problem(block, path[2], data) or (
                    f"block '{block}': '{path[2]}' must be {spec['x-expected']}, "
                    f"got {_root_value(error, path)!r}")
            if error.validator in ranges and "x-range" in spec:
                return (f"block '{block}': parameter '{path[2]}' must be {spec['x-range']}, "
                        f"got {error.instance:g}")
            wanted = spec.get("x-expected", "another value")
            got = _root_value(error, path)
            return f"block '{block}': parameter '{path[2]}' must be {wanted}, got {got!r}"
    if len(path) >= 2 and path[0] == "simulation":
        return _setting_words(path[1], data) or \
            f"simulation: '{path[1]}' {_setting_problem(error)}"
    return f"{where or 'the diagram'}: {error.message}"


def _block_entry(schema: dict[str, Any], data: Any, block: str) -> dict[str, Any] | None:
    """The schema of the type of ``block`` in ``data``, if that type is known."""
    entry = (data.get("blocks") or {}).get(block) if isinstance(data, dict) else None
    kind = entry.get("type") if isinstance(entry, dict) else None
    return schema["$defs"].get(kind) if isinstance(kind, str) and kind != "block" else None


def _root_value(error, path: list) -> Any:
    """The parameter's whole value (the error may be about one element of it)."""
    return error.instance if len(path) == 3 else f"... {error.instance!r} at {path[3:]}"


def _setting_problem(error) -> str:
    """What is wrong with a setting's value, as ``SimulationSettings.from_dict`` says it."""
    value = error.instance
    if error.validator == "enum":
        choices = ", ".join(str(c) for c in error.validator_value if c is not None)
        return f"must be one of {choices}, got {value!r}"
    wanted = error.validator_value if error.validator == "type" else None
    if wanted == "integer" and isinstance(value, (int, float)) and not isinstance(value, bool):
        return f"must be a whole number, got {value!r}"
    if wanted in ("integer", "number"):
        return f"must be a number, got {value!r}"
    if wanted == "boolean":
        return f"must be true or false, got {value!r}"
    if wanted in ("string", ["string", "null"]):
        return f"must be a string, got {value!r}"
    return error.message


def _setting_words(key: str, data: dict) -> str | None:
    """What the settings themselves say of ``simulation.<key>`` alone (the loader's
    sentence), or None if they accept it."""
    try:
        SimulationSettings.from_dict({key: data["simulation"][key]})
    except SettingError as error:
        return error.message
    return None


def _option_problem(block: str, option: str, data: dict) -> str | None:
    """What the block options themselves say of ``option`` alone, or None."""
    try:
        options_from_entry(block, {option: data["blocks"][block][option]})
    except BlockOptionError as error:
        return error.message
    return None
