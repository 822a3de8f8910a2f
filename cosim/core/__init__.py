"""The engine's core: the block contract, diagrams, settings, errors, math and methods.

Imports nothing else of cosim (a test enforces it), so a block library needs only this:

    from cosim.core import Block, Param
"""
import importlib

#: the names of the contract, imported on first use (PEP 562): importing one module of
#: cosim.core (the errors, for the command line) does not import them all
_LAZY = {"Block": "cosim.core.block", "Param": "cosim.core.block", "Port": "cosim.core.block",
         "Reset": "cosim.core.block",
         "Diagram": "cosim.core.diagram", "SimulationSettings": "cosim.core.settings"}

__all__ = ["Block", "Param", "Port", "Reset", "Diagram", "SimulationSettings"]


def __getattr__(name: str):
    """Import a name of the contract on first use."""
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'cosim.core' has no attribute '{name}'")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
