"""The block types a diagram may name: the block library (``blocks/``), the block types of
installed ``cosim.blocks`` entry points, a diagram's own ``library:`` files and modules
(``cosim.loading.user_library``), and ``fmu``.

This is the only module of the engine that imports ``blocks``: everything else asks here,
so the library can grow (or be replaced) without the engine knowing its classes.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

from cosim.core.block import Block
from cosim.core.errors import DiagramError
from cosim.loading.user_library import BlockType, entry_point_types

#: builds a block from (name, parameters, the folder of the YAML file)
BlockFactory = Callable[[str, dict[str, Any], Path], Block]
#: the types the loader expands itself, with what they are (``cosim blocks``)
LOADER_TYPES = {"fmu": "an FMU (cosim.fmi)", "ssp": "an SSP system (cosim.ssp)",
                "subsystem": "a diagram inside a diagram (cosim.loading.subsystems)"}


def library_classes() -> dict[str, type[Block]]:
    """The library's block classes by their YAML ``type`` (blocks.LIBRARY)."""
    import blocks
    return dict(blocks.LIBRARY)


def library_types() -> dict[str, BlockType]:
    """Every block type of every diagram: the library's, then the entry points' (a clash
    between them is a DiagramError)."""
    builtin = {name: BlockType(cls, cls.__module__) for name, cls in library_classes().items()}
    return entry_point_types(builtin)


def block_factories(types: dict[str, BlockType] | None = None) -> dict[str, BlockFactory]:
    """Every YAML ``type`` and how to build a block of it: the classes of ``types`` (default
    ``library_types()``), and ``fmu`` (opened from a file relative to the YAML's folder)."""
    types = library_types() if types is None else types
    factories: dict[str, BlockFactory] = {
        name: (lambda cls: lambda block, params, base: cls(block, **_paths(cls, params, base)))(
            entry.cls) for name, entry in types.items()}
    factories["fmu"] = _fmu_block
    return factories


def _paths(cls: type[Block], params: dict[str, Any], base: Path) -> dict[str, Any]:
    """The parameters a class names in ``path_parameters`` (a table's ``file``) made
    relative to the YAML's folder."""
    names = getattr(cls, "path_parameters", ())
    if not names:
        return params
    return {k: str(base / v) if k in names and isinstance(v, str) else v
            for k, v in params.items()}


def reserved_types(types: dict[str, BlockType], file: str | None = None,
                   line: int | None = None) -> dict[str, BlockType]:
    """``types``, refusing a user type that takes a name the loader expands itself (a
    DiagramError located at ``file``, ``line``: the diagram's ``library:``)."""
    for name, entry in types.items():
        if name in LOADER_TYPES:
            raise DiagramError(f"block type '{name}' of {entry.origin} (class "
                               f"{entry.cls.__name__}) takes the name of cosim's own type "
                               f"'{name}' ({LOADER_TYPES[name]}): rename its type_name",
                               file=file, line=line)
    return types


def _fmu_block(name: str, params: dict[str, Any], base_dir: Path) -> Block:
    """A ``type: fmu`` block (fmpy is imported only for diagrams that have one)."""
    from cosim.fmi.importer.factory import make_fmu_block
    return make_fmu_block(name, params, base_dir)
