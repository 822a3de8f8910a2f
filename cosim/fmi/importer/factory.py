"""The YAML ``type: fmu`` block: open the FMU, pick its interface, build the right block.

Kept apart from the block classes so that the co-simulation block (``block``) and the
model-exchange block (``model_exchange``, a subclass of it) do not import each other.
"""
from __future__ import annotations

import os
from pathlib import Path

from cosim.core.block import Block
from cosim.core.errors import ParameterError
from cosim.fmi.importer.block import CoSimulationFmu
from cosim.fmi.importer.description import open_fmu
from cosim.fmi.importer.model_exchange import ModelExchangeFmu


def make_fmu_block(name: str, params: dict, base_dir: Path) -> Block:
    """Build an FMU block from its YAML entry; ``path`` is relative to ``base_dir``."""
    params = dict(params)
    path, interface = params.get("path"), params.get("interface")
    if path is None:
        raise ParameterError(name, "path", "is missing (the .fmu file)")
    if not isinstance(path, str) or not path:
        raise ParameterError(name, "path", f"must be the path of an .fmu file, got {path!r}")
    if interface not in (None, "cs", "me"):
        raise ParameterError(name, "interface", f"must be cs or me, got {interface!r}")
    resolved = Path(os.path.normpath(Path(base_dir) / path))
    params["path"] = str(resolved)
    strict = params.get("strict", False)
    if not isinstance(strict, bool):
        raise ParameterError(name, "strict", f"must be true or false, got {strict!r}")
    fmu = open_fmu(resolved, strict=strict)
    interface = fmu.choose_interface(interface)
    fmu.check_binary(interface)
    if interface == "me":
        return ModelExchangeFmu(name, fmu, interface, **params)
    return CoSimulationFmu(name, fmu, interface, **params)
