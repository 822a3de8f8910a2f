"""Reading YAML while keeping the line of every value, so errors can point at it.

``load_yaml`` returns plain Python data (dicts, lists, scalars) and a ``LineMap`` that
gives the 1-based line of any value by its path of keys and indices, e.g.
``lines.line("blocks", "vsc", "phi")``. Paths that do not exist fall back to the line of
their nearest existing parent.

Numbers are read as YAML 1.2 writes them: PyYAML follows YAML 1.1, where ``1e-3`` (no dot)
and ``1.0e6`` (no sign on the exponent) are strings; ``NumberLoader`` reads them as floats,
as a user means them. ``read_value`` reads one command-line value (``--set``, ``--grid``)
the same way.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import re

import yaml

from cosim.core.errors import DiagramError

FLOAT_TAG = "tag:yaml.org,2002:float"
#: a float of the YAML 1.2 core schema: 1e-3, 5E+4, 1.0e6, .5, 2., -0.25, .inf, .nan
YAML12_FLOAT = re.compile(r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+\.[0-9]*|[0-9]+[eE][-+]?[0-9]+|
                                 [0-9]+\.[0-9]*[eE][-+]?[0-9]+|\.[0-9]+[eE][-+]?[0-9]+)
                              |[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""", re.X)


class NumberLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 floats (``1e-3`` is a number, not a string)."""


NumberLoader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != FLOAT_TAG]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
NumberLoader.add_implicit_resolver(FLOAT_TAG, YAML12_FLOAT, list("-+0123456789."))


def read_value(text: str) -> object:
    """One value from the command line, read as YAML 1.2 (``1e-3``, ``[1, 2]``, ``gs``);
    text that is not YAML is kept as it is."""
    try:
        return yaml.load(text, Loader=NumberLoader)
    except yaml.YAMLError:
        return text


class LineMap:
    """Lines of the values of one YAML document, keyed by path."""

    def __init__(self, file: str, lines: dict[tuple, int]):
        self.file = file
        self._lines = lines

    def line(self, *path: Any) -> int | None:
        """Line of the value at ``path``, or of its nearest existing parent."""
        path = tuple(path)
        while path:
            if path in self._lines:
                return self._lines[path]
            path = path[:-1]
        return self._lines.get((), None)

    def key_line(self, *path: Any) -> int | None:
        """Line of the key that names the value at ``path`` (for mappings)."""
        return self._lines.get(("key",) + tuple(path)) or self.line(*path)


def _convert(node: yaml.Node, path: tuple, lines: dict[tuple, int], file: str) -> Any:
    lines[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        result: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            key = yaml.load(yaml.serialize(key_node), Loader=NumberLoader) if not isinstance(
                key_node, yaml.ScalarNode) else _scalar(key_node)
            if key in result:
                raise DiagramError(f"duplicate key '{key}'", file=file,
                                   line=key_node.start_mark.line + 1)
            lines[("key",) + path + (key,)] = key_node.start_mark.line + 1
            result[key] = _convert(value_node, path + (key,), lines, file)
        return result
    if isinstance(node, yaml.SequenceNode):
        return [_convert(item, path + (i,), lines, file) for i, item in enumerate(node.value)]
    return _scalar(node)


def _scalar(node: yaml.ScalarNode) -> Any:
    loader = NumberLoader("")
    try:
        return loader.construct_object(node, deep=True)
    finally:
        loader.dispose()


def parse_yaml(text: str, file: str) -> tuple[Any, LineMap]:
    """Parse YAML text; a syntax error becomes a DiagramError with its line."""
    try:
        node = yaml.compose(text, Loader=NumberLoader)
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        line = mark.line + 1 if mark else None
        problem = error.problem or str(error)
        raise DiagramError(f"YAML syntax error: {problem}", file=file, line=line) from None
    except yaml.YAMLError as error:
        raise DiagramError(f"YAML error: {error}", file=file) from None
    lines: dict[tuple, int] = {}
    data = {} if node is None else _convert(node, (), lines, file)
    return data, LineMap(file, lines)


def load_yaml(path: str | Path) -> tuple[Any, LineMap]:
    """Read and parse a YAML file; a missing file is a DiagramError."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DiagramError("no such file", file=str(path)) from None
    except UnicodeDecodeError as error:
        raise DiagramError(f"not a text file: a diagram is UTF-8 YAML, but byte "
                           f"{error.object[error.start]:#04x} at offset {error.start} is not "
                           f"UTF-8", file=str(path)) from None
    except IsADirectoryError:
        raise DiagramError("is a folder, not a YAML diagram file", file=str(path)) from None
    except OSError as error:
        raise DiagramError(f"cannot read file: {error.strerror}", file=str(path)) from None
    return parse_yaml(text, str(path))
