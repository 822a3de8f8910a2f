"""The JSON schema of the diagram format, generated from the block library and the run
settings (``cosim.loading.conformance`` checks a diagram against it: the first pass of
``cosim validate``).

Nothing here is a hand-written list: the sections are the loader's ``SECTIONS``, the
``simulation:`` keys the fields of ``SimulationSettings`` (their type from the default,
their description from the field's comment, the choices of a field ``x`` from the settings
module's tuple ``X`` or ``XS``, or the one named in ``CHOICE_TUPLES``), the block types
``library_classes()`` and ``fmu``, each with its parameters (kind, unit, default, range,
choices, doc) and the master's block options (``block_options.OPTION_NAMES``), the metric
operations ``OPERATIONS``. A new setting, block type, parameter or option is in the schema
as soon as it is in the code.

Editors read it through the YAML language server (see the README):

    # yaml-language-server: $schema=diagram.schema.json
"""
from __future__ import annotations

import inspect
import re
import types
import typing
from dataclasses import MISSING, fields, is_dataclass
from typing import Any

from cosim.core import block_options
from cosim.core import settings as settings_module
from cosim.core.block import REQUIRED, Block, Param
from cosim.core.settings import SimulationSettings
from cosim.loading import library

DIALECT = "https://json-schema.org/draft/2020-12/schema"
#: settings whose choices are a tuple of the settings module under another name
CHOICE_TUPLES = {"solver": "SOLVERS", "coupling": "COUPLINGS", "engine": "ENGINES",
                 "method": "MONOLITHIC_METHODS"}
PLOT_KEYS = {"time": ("kind", "signals", "title", "ylabel", "labels"),
             "xy": ("kind", "x", "y", "title", "xlabel", "ylabel", "labels")}


# -- the schema -------------------------------------------------------------------------------
def _number(param: Param) -> dict[str, Any]:
    """A number with the parameter's range."""
    schema: dict[str, Any] = {"type": "number"}
    if param.minimum is not None:
        schema["exclusiveMinimum" if param.exclusive_minimum else "minimum"] = param.minimum
    if param.maximum is not None:
        schema["maximum"] = param.maximum
    return schema


def limits(param: Param) -> str:
    """A parameter's range in words: ``> 0``, ``>= 0 <= 1`` or ""."""
    return " ".join(filter(None, [param.describe_range(), f"<= {param.maximum:g}"
                                  if param.maximum is not None else ""]))


def expected(param: Param) -> str:
    """What a parameter's value must be, in words (for messages)."""
    limits_text = limits(param)
    number = "a number" + (f" {limits_text}" if limits_text else "")
    return {"float": number, "int": "a whole number" + (f" {limits_text}" if limits_text else ""),
            "bool": "true or false",
            "str": "one of " + ", ".join(map(str, param.choices)) if param.choices
            else "a string",
            "vector": f"{number} or a list of them",
            "matrix": "a list of rows of numbers, all of one length"}.get(param.kind,
                                                                        "any value")


def parameter_schema(param: Param) -> dict[str, Any]:
    """The schema of one block parameter: kind, range, choices, unit, default, doc."""
    kinds: dict[str, dict[str, Any]] = {
        "float": _number(param),
        "int": dict(_number(param), type="integer"),
        "bool": {"type": "boolean"},
        "str": {"type": "string", **({"enum": list(param.choices)} if param.choices else {})},
        "vector": {"anyOf": [_number(param),
                             {"type": "array", "minItems": 1, "items": _number(param)}]},
        "matrix": {"type": "array", "items": {"type": "array", "items": {"type": "number"}}},
    }
    schema = dict(kinds.get(param.kind, {}))
    if param.default is None and param.kind != "any":     # optional, no value: null allowed
        schema = {"anyOf": [schema, {"type": "null"}]}
    words = [param.doc, f"unit: {param.unit}" if param.unit else "", f"kind: {param.kind}",
             "structural (fixed at export)" if param.structural else ""]
    schema["description"] = "; ".join(w for w in words if w)
    if param.default is not REQUIRED and param.default is not None:
        schema["default"] = param.default
    if param.unit:
        schema["x-unit"] = param.unit
    schema["x-expected"] = expected(param)
    if limits(param):
        schema["x-range"] = limits(param)
    return schema


def option_schemas() -> dict[str, dict[str, Any]]:
    """The master's options a block entry may carry beside its parameters
    (``block_options.OPTION_NAMES``), typed by the fields of ``BlockOptions`` and described
    by the module's docstring."""
    found = re.findall(r"``(\w+)``(?: \([^)]*\))?: ([^\n]+(?:\n  [^\n-][^\n]*)*)",
                       block_options.__doc__ or "")
    docs = {name: " ".join(text.split()) for name, text in found}
    types = {f.name: str(f.type) for f in fields(block_options.BlockOptions)}
    schemas = {}
    for name in block_options.OPTION_NAMES:
        kind = types.get(name, "")
        if "int" in kind:
            orders = list(getattr(block_options, "EXTRAPOLATION_ORDERS", ()))
            schema: dict[str, Any] = {"enum": orders} if orders else {"type": "integer"}
            wanted = "one of " + ", ".join(map(str, orders)) if orders else "a whole number"
        else:
            schema, wanted = {"type": "number", "minimum": 0.0}, "a number >= 0 (s)"
        if name in docs:
            schema["description"] = docs[name]
        schema["x-expected"] = wanted
        schema["x-option"] = True
        schemas[name] = schema
    return schemas


#: a block entry's ``units:`` (cosim.core.units)
UNITS_SCHEMA = {"type": "object", "additionalProperties": {"type": "string"},
                "description": "units of the block's ports, {port: unit}, e.g. {y: rad/s}, "
                               "for ports whose block type declares none"}
SCALE_DOC = ("factor converting the source's unit into the target's (mm into m: 0.001); a "
             "gain block <target block>_<port>_scale of that value is put in the connection")


def block_schema(type_name: str, cls: type[Block]) -> dict[str, Any]:
    """The schema of a block entry of one type: ``type``, its parameters and the master's
    options, no others."""
    properties: dict[str, Any] = {"type": {"const": type_name}}
    properties.update({p.name: parameter_schema(p) for p in cls.params})
    properties.update(option_schemas())
    properties["units"] = UNITS_SCHEMA
    step_defaults = getattr(cls, "step_defaults", ())       # the loader gives the step
    required = ["type"] + [p.name for p in cls.params
                           if p.default is REQUIRED and p.name not in step_defaults]
    return {"description": cls.doc, "type": "object", "properties": properties,
            "required": required, "additionalProperties": False}


def block_types(extra: dict[str, type[Block]] | None = None) -> dict[str, type[Block]]:
    """Every type a diagram may name, with its class: the library, the entry points' types,
    ``extra`` (a diagram's ``library:``), ``fmu`` and ``ssp`` (``subsystem`` has a schema of
    its own, ``subsystem_schema``)."""
    from cosim.fmi.importer.block import CoSimulationFmu  # its parameters; fmpy with it
    from cosim.ssp.system_block import SspSystem

    types = {name: entry.cls for name, entry in library.library_types().items()}
    types.update(extra or {})
    types["fmu"] = CoSimulationFmu
    types["ssp"] = SspSystem
    return types


def subsystem_schema() -> dict[str, Any]:
    """A ``type: subsystem`` entry (its inner blocks are checked when it is flattened)."""
    mapping = {"type": "object", "additionalProperties": {
        "anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}]}}
    return {"description": "a diagram inside the diagram (docs/blocks.md section 8)",
            "type": "object", "additionalProperties": False, "required": ["type"],
            "properties": {"type": {"const": "subsystem"}, "diagram": {"type": "string"},
                           "blocks": {"type": "object"},
                           "connections": {"type": ["array", "null"]},
                           "inputs": mapping, "outputs": mapping,
                           "parameters": {"type": "object"},
                           "library": {"type": "array", "items": {"type": "string"}}}}


def _comments() -> dict[str, str]:
    """The comment after each field of SimulationSettings (its description)."""
    source = inspect.getsource(SimulationSettings)
    found = {}
    for match in re.finditer(r"^\s+(\w+): [^=\n]+=[^#\n]*#\s*(.+)$", source, re.MULTILINE):
        found[match.group(1)] = match.group(2).strip()
    return found


JSON_TYPES = {bool: "boolean", int: "integer", float: "number", str: "string"}


def type_schema(hint: Any) -> dict[str, Any]:
    """The schema of a field's type: a plain type, ``X | None``, or a dataclass (a mapping
    of its fields, those without a default required)."""
    options = [a for a in typing.get_args(hint) if a is not type(None)] \
        if typing.get_origin(hint) in (typing.Union, types.UnionType) else [hint]
    optional = len(options) < len(typing.get_args(hint) or [hint])
    if len(options) == 1 and is_dataclass(options[0]):
        inner = typing.get_type_hints(options[0])
        schema: dict[str, Any] = {
            "type": "object", "additionalProperties": False,
            "properties": {f.name: type_schema(inner[f.name]) for f in fields(options[0])},
            "required": [f.name for f in fields(options[0])
                         if f.default is MISSING and f.default_factory is MISSING]}
        return {"anyOf": [schema, {"type": "null"}]} if optional else schema
    names = [JSON_TYPES[o] for o in options if o in JSON_TYPES]
    if not names:
        return {}
    if optional:
        names.append("null")
    return {"type": names if len(names) > 1 else names[0]}


def settings_schema() -> dict[str, Any]:
    """The ``simulation:`` section: one key per field of SimulationSettings."""
    comments, properties = _comments(), {}
    hints = typing.get_type_hints(SimulationSettings)
    for field in fields(SimulationSettings):
        default = field.default if field.default is not MISSING else None
        schema = type_schema(hints[field.name])
        names = [CHOICE_TUPLES.get(field.name), field.name.upper(), f"{field.name.upper()}S"]
        choices = next((getattr(settings_module, n) for n in names
                        if n and hasattr(settings_module, n)), None)
        if isinstance(choices, tuple) and all(isinstance(c, str) for c in choices):
            schema["enum"] = list(choices) + ([None] if default is None else [])
        if default is not None:
            schema["default"] = default
        if field.name in comments:
            schema["description"] = comments[field.name]
        properties[field.name] = schema
    return {"type": ["object", "null"], "properties": properties, "additionalProperties": False,
            "description": "how the diagram is run (times in s)"}


def _signal_list() -> dict[str, Any]:
    """One signal or a list of them (``plots: x:``)."""
    return {"anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}]}


def _plots_schema() -> dict[str, Any]:
    """A time plot or an xy plot."""
    strings = {"title": {"type": "string"}, "xlabel": {"type": "string"},
               "ylabel": {"type": "string"},
               "labels": {"type": "array", "items": {"type": "string"}}}
    time_plot = {"type": "object", "required": ["signals"], "additionalProperties": False,
                 "properties": {"kind": {"const": "time"},
                                "signals": {"type": "array", "items": {"type": "string"}},
                                **{k: strings[k] for k in ("title", "ylabel", "labels")}}}
    xy_plot = {"type": "object", "required": ["kind", "x", "y"], "additionalProperties": False,
               "properties": {"kind": {"const": "xy"}, "x": _signal_list(), "y": _signal_list(),
                              **strings}}
    return {"type": "object", "additionalProperties": {
        "if": {"type": "object", "required": ["kind"], "properties": {"kind": {"const": "xy"}}},
        "then": xy_plot, "else": time_plot}}


def diagram_schema(extra: dict[str, type[Block]] | None = None) -> dict[str, Any]:
    """The JSON schema (draft 2020-12) of a diagram file; ``extra``: block types of the
    diagram's own ``library:``."""
    from cosim.loading.loader import SECTIONS
    from cosim.output.metrics import OPERATIONS

    types = block_types(extra)
    names = sorted([*types, "subsystem"])
    dispatch = [{"if": {"properties": {"type": {"const": name}}, "required": ["type"]},
                 "then": {"$ref": f"#/$defs/{name}"}} for name in names]
    sections: dict[str, Any] = {
        "title": {"type": "string"}, "description": {"type": "string"},
        "library": {"type": ["array", "null"], "items": {"type": "string"},
                    "description": "Python files (relative to this file) or modules of "
                                   "block types of one's own"},
        "simulation": settings_schema(),
        "blocks": {"type": "object", "minProperties": 1,
                   "additionalProperties": {"$ref": "#/$defs/block"}},
        "connections": {"type": ["array", "null"], "items": {"anyOf": [
            {"type": "array", "items": {"type": "string"}, "minItems": 2, "maxItems": 2},
            {"type": "object", "required": ["from", "to"], "additionalProperties": False,
             "properties": {"from": {"type": "string"}, "to": {"type": "string"},
                            "scale": {"type": "number", "description": SCALE_DOC}}}]}},
        "record": {"type": ["array", "null"], "items": {"type": "string"}},
        "metrics": {"type": ["object", "null"], "additionalProperties": {
            "type": "object", "required": ["signal", "op"], "additionalProperties": False,
            "properties": {"signal": {"type": "string"}, "op": {"enum": list(OPERATIONS)},
                           "from": {"type": "number"}, "to": {"type": "number"}}}},
        "plots": _plots_schema(),
    }
    return {
        "$schema": DIALECT,
        "title": "cosim diagram",
        "description": "A block diagram for cosim: blocks, connections and how to run it.",
        "type": "object",
        "properties": {name: sections.get(name, {}) for name in SECTIONS},
        "required": ["blocks"],
        "additionalProperties": False,
        "$defs": {"block": {"type": "object", "required": ["type"],
                            "properties": {"type": {"enum": names}},
                            "allOf": dispatch},
                  **{name: block_schema(name, cls) for name, cls in types.items()},
                  "subsystem": subsystem_schema()},
    }
