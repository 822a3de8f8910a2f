"""The block types a diagram may name: the block library (``blocks/``) and ``fmu``.

This is the only module of the engine that imports ``blocks``: everything else asks here,
so the library can grow (or be replaced) without the engine knowing its classes.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

from cosim.core.block import Block

#: builds a block from (name, parameters, the folder of the YAML file)
BlockFactory = Callable[[str, dict[str, Any], Path], Block]


def library_classes() -> dict[str, type[Block]]:
    """The library's block classes by their YAML ``type``."""
    import blocks
    return dict(blocks.LIBRARY)


def block_factories() -> dict[str, BlockFactory]:
    """Every YAML ``type`` and how to build a block of it: the library's classes, and
    ``fmu`` (opened from a file relative to the YAML's folder)."""
    factories: dict[str, BlockFactory] = {
        name: (lambda cls: lambda block, params, base: cls(block, **params))(cls)
        for name, cls in library_classes().items()}
    factories["fmu"] = _fmu_block
    return factories


def _fmu_block(name: str, params: dict[str, Any], base_dir: Path) -> Block:
    """A ``type: fmu`` block (fmpy is imported only for diagrams that have one)."""
    from cosim.fmi.importer.factory import make_fmu_block
    return make_fmu_block(name, params, base_dir)
