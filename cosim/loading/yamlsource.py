"""Reading YAML while keeping the line of every value, so errors can point at it.

``load_yaml`` returns plain Python data (dicts, lists, scalars) and a ``LineMap`` that
gives the 1-based line of any value by its path of keys and indices, e.g.
``lines.line("blocks", "vsc", "phi")``. Paths that do not exist fall back to the line of
their nearest existing parent.

Numbers are read as YAML 1.2 writes them: PyYAML follows YAML 1.1, where ``1e-3`` (no dot)
and ``1.0e6`` (no sign on the exponent) are strings; ``NumberLoader`` reads them as floats,
as a user means them. ``read_value`` reads one command-line value (``--set``, ``--grid``)
the same way.

A document is screened before anything is built from it (``screen``, on PyYAML's event
stream, which is not recursive): its size, its nesting depth, the values its aliases expand
to (a "billion laughs" is refused in milliseconds), a recursive alias, and any tag beyond
YAML's plain ones (``!!python/...``); then keys must be plain values and numbers short
(``cosim.core.limits``). Each refusal is a one-line DiagramError with the line.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from cosim.core.errors import DiagramError
from cosim.core.limits import how_to_raise, limit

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


#: the tags a diagram may use: YAML's plain values, no language-specific objects
PLAIN_TAGS = {f"tag:yaml.org,2002:{kind}" for kind in
              ("str", "int", "float", "bool", "null", "seq", "map")} | {"!"}
NUMBER_TAGS = {"tag:yaml.org,2002:int", "tag:yaml.org,2002:float"}


def screen(text: str, file: str) -> None:
    """Refuse, before any node is built, a document too large, too deep, whose aliases
    expand to too many values, with a recursive alias, or with a tag that is not plain."""
    if len(text) > limit("yaml_bytes"):
        raise DiagramError(f"the document has {len(text)} characters "
                           f"{how_to_raise('yaml_bytes')}", file=file)
    most_values, most_depth = limit("yaml_values"), limit("yaml_depth")
    open_frames: list[tuple[str | None, int]] = []   # (anchor, values before it) when open
    weights: dict[str, int] = {}            # the values of each anchored node, expanded
    values = 0                              # the values so far, every alias expanded
    try:
        for event in yaml.parse(text, Loader=NumberLoader):
            line = event.start_mark.line + 1
            tag = getattr(event, "tag", None)
            if tag is not None and tag not in PLAIN_TAGS:
                raise DiagramError(f"the tag {shown_tag(tag)} is not allowed (a diagram "
                                   f"holds plain values only)", file=file, line=line)
            if isinstance(event, yaml.AliasEvent):
                if any(anchor == event.anchor for anchor, _ in open_frames):
                    raise DiagramError(f"the alias *{event.anchor} refers to a value that "
                                       f"contains it (a recursive alias)", file=file, line=line)
                values += weights.get(event.anchor, 1)
            elif isinstance(event, yaml.CollectionStartEvent):
                open_frames.append((event.anchor, values))
                values += 1
                if len(open_frames) > most_depth:
                    raise DiagramError(f"lists and mappings nested more than {most_depth} "
                                       f"deep {how_to_raise('yaml_depth')}", file=file,
                                       line=line)
            elif isinstance(event, yaml.CollectionEndEvent):
                anchor, before = open_frames.pop()
                if anchor is not None:
                    weights[anchor] = values - before
            elif isinstance(event, yaml.ScalarEvent):
                values += 1
                if event.anchor is not None:
                    weights[event.anchor] = 1
            if values > most_values:
                raise DiagramError(f"the document's aliases expand to more than {most_values}"
                                   f" values {how_to_raise('yaml_values')}", file=file,
                                   line=line)
    except yaml.YAMLError:
        return                     # a syntax error: compose reports it, with its line


def shown_tag(tag: str) -> str:
    """``'!!python/name:os.system'`` for ``tag:yaml.org,2002:python/name:os.system``."""
    return shown(tag.replace("tag:yaml.org,2002:", "!!", 1))


def shown(text: object) -> str:
    """``text`` quoted for a message, control characters escaped (an ESC sequence from a
    file is shown as ``\\x1b``, never sent to the terminal)."""
    return repr(str(text))


def _convert(node: yaml.Node, path: tuple, lines: dict[tuple, int], file: str) -> Any:
    lines[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        result: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                kind = "list" if isinstance(key_node, yaml.SequenceNode) else "mapping"
                raise DiagramError(f"a key must be a plain value (a name or a number), not a "
                                   f"{kind}", file=file, line=key_node.start_mark.line + 1)
            key = _scalar(key_node, file)
            if key in result:
                raise DiagramError(f"duplicate key {shown(key)}", file=file,
                                   line=key_node.start_mark.line + 1)
            lines[("key",) + path + (key,)] = key_node.start_mark.line + 1
            result[key] = _convert(value_node, path + (key,), lines, file)
        return result
    if isinstance(node, yaml.SequenceNode):
        return [_convert(item, path + (i,), lines, file) for i, item in enumerate(node.value)]
    return _scalar(node, file)


def _scalar(node: yaml.ScalarNode, file: str | None = None) -> Any:
    if node.tag in NUMBER_TAGS and len(node.value) > limit("number_chars"):
        raise DiagramError(f"a number of {len(node.value)} characters "
                           f"{how_to_raise('number_chars')}", file=file,
                           line=node.start_mark.line + 1)
    loader = NumberLoader("")
    try:
        return loader.construct_object(node, deep=True)
    except (yaml.YAMLError, ValueError) as error:
        problem = getattr(error, "problem", None) or str(error)
        raise DiagramError(f"cannot read the value {shown(node.value[:40])}: {problem}",
                           file=file, line=node.start_mark.line + 1) from None
    finally:
        loader.dispose()


def parse_yaml(text: str, file: str) -> tuple[Any, LineMap]:
    """Parse YAML text (screened first: ``screen``); a syntax error becomes a DiagramError
    with its line."""
    screen(text, file)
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
        if path.is_file() and path.stat().st_size > limit("yaml_bytes"):   # before reading
            raise DiagramError(f"the file has {path.stat().st_size} bytes "
                               f"{how_to_raise('yaml_bytes')}", file=str(path))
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
