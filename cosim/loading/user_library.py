"""Blocks of one's own: a diagram's ``library:`` list and the ``cosim.blocks`` entry points.

A YAML diagram may name ``library: [my_blocks.py, mypackage.blocks]``: Python files
(relative to the YAML's folder) or importable modules. Every ``Block`` subclass defined in
one (its ``__module__`` is that module) with a ``type_name`` joins the library for that
diagram (and the subsystems inside it). An installed package may offer blocks to every
diagram through the entry-point group ``cosim.blocks``: an entry point names a module
(its Block subclasses, as above) or one Block subclass.

A type name that is already taken (by the library, an entry point or another of the
diagram's libraries) by a different class is a ``DiagramError`` naming the YAML file and
line and where both classes come from.
"""
from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

from cosim.core.block import Block
from cosim.core.errors import CosimError, DiagramError

#: the entry-point group through which installed packages offer block types
ENTRY_POINT_GROUP = "cosim.blocks"


@dataclass(frozen=True)
class BlockType:
    """A block class and where it comes from (``cosim blocks`` prints ``origin``)."""

    cls: type[Block]
    origin: str


def defined_where(cls: type) -> str:
    """``file line N`` of a class's definition, or its module's name."""
    try:
        return f"{inspect.getsourcefile(cls)} line {inspect.getsourcelines(cls)[1]}"
    except (OSError, TypeError):
        return cls.__module__


def block_classes_of(module: ModuleType) -> list[type[Block]]:
    """The Block subclasses a module defines itself (not those it imports), with a type."""
    return [value for value in vars(module).values()
            if isinstance(value, type) and issubclass(value, Block) and value is not Block
            and value.__module__ == module.__name__ and value.type_name]


_FILE_MODULES: dict[Path, ModuleType] = {}


def _import_file(path: Path) -> ModuleType:
    """A Python file imported once per process under a name of its own."""
    path = path.resolve()
    if path in _FILE_MODULES:
        return _FILE_MODULES[path]
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:10]
    name = f"cosim_user_blocks.{path.stem}_{digest}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"not a Python file: {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    _FILE_MODULES[path] = module
    return module


def import_library(entry: Any, base_dir: Path) -> tuple[ModuleType, str]:
    """The module an entry of ``library:`` names, and how to name it in messages.
    Raises DiagramError (without a location) if it cannot be imported."""
    if not isinstance(entry, str) or not entry.strip():
        raise DiagramError(f"library: expected a Python file (my_blocks.py) or a module "
                           f"name (mypackage.blocks), got {entry!r}")
    try:
        if entry.endswith(".py"):
            path = base_dir / entry
            if not path.is_file():
                raise DiagramError(f"library '{entry}': no such file ({path})")
            return _import_file(path), str(path)
        return importlib.import_module(entry), entry
    except CosimError:
        raise
    except Exception as error:                       # whatever the user's code raises
        where = ""
        tb = error.__traceback__
        while tb is not None and tb.tb_next is not None:
            tb = tb.tb_next
        if tb is not None:
            where = f" ({Path(tb.tb_frame.f_code.co_filename).name} line {tb.tb_lineno})"
        raise DiagramError(f"library '{entry}' cannot be imported: "
                           f"{type(error).__name__}: {error}{where}") from None


def add_types(known: dict[str, BlockType], classes: list[type[Block]], origin: str
              ) -> dict[str, BlockType]:
    """``known`` with ``classes`` added; DiagramError (no location) on a clash."""
    result = dict(known)
    for cls in classes:
        taken = result.get(cls.type_name)
        if taken is not None and taken.cls is not cls:
            raise DiagramError(f"block type '{cls.type_name}' of {origin} (class "
                               f"{cls.__name__}, {defined_where(cls)}) clashes with the "
                               f"type of that name from {taken.origin} (class "
                               f"{taken.cls.__name__}): rename its type_name")
        result[cls.type_name] = BlockType(cls, origin)
    return result


def with_diagram_libraries(known: dict[str, BlockType], entries: Any, file: str,
                           line_of, base_dir: Path) -> dict[str, BlockType]:
    """``known`` with the block types of a diagram's ``library:`` list added. ``line_of(i)``
    is the line of entry i; errors carry the file and that line."""
    if entries is None:
        return known
    if not isinstance(entries, list):
        raise DiagramError("'library' must be a list of Python files or module names",
                           file=file, line=line_of(None))
    result = known
    for i, entry in enumerate(entries):
        try:
            module, origin = import_library(entry, base_dir)
            classes = block_classes_of(module)
            if not classes:
                raise DiagramError(f"library '{entry}' defines no Block subclass with a "
                                   f"type_name")
            result = add_types(result, classes, f"library {origin}")
        except CosimError as error:
            raise error.located(file, line_of(i))
    return result


def entry_point_types(known: dict[str, BlockType]) -> dict[str, BlockType]:
    """``known`` with the block types of every installed ``cosim.blocks`` entry point."""
    from importlib.metadata import entry_points

    result = known
    for point in entry_points(group=ENTRY_POINT_GROUP):
        dist = getattr(getattr(point, "dist", None), "name", None)
        origin = f"entry point {point.name} = {point.value}" + (f" ({dist})" if dist else "")
        try:
            loaded = point.load()
        except Exception as error:
            raise DiagramError(f"{origin} (group {ENTRY_POINT_GROUP}) cannot be loaded: "
                               f"{type(error).__name__}: {error}") from None
        if isinstance(loaded, ModuleType):
            classes = block_classes_of(loaded)
        elif isinstance(loaded, type) and issubclass(loaded, Block) and loaded.type_name:
            classes = [loaded]
        else:
            raise DiagramError(f"{origin} (group {ENTRY_POINT_GROUP}) is neither a module "
                               f"nor a Block subclass with a type_name")
        result = add_types(result, classes, origin)
    return result
