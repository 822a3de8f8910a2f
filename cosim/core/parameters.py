"""A block's parameter values, read as attributes (``block.p.m2``) and read-only once the
block is built.

A block derives what it needs from its parameters when it is built (ports, state size,
constants its equations use), so a value changed afterwards would be half applied and
never validated. ``Diagram.set("plant.m2", v)`` is the one way to change a parameter of a
built block: it builds the block again with the value checked as the YAML's are.
"""
from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from cosim.core.errors import ParameterError


class Parameters(SimpleNamespace):
    """The validated parameter values of the block ``_block_name``; ``freeze`` makes
    them read-only (a ParameterError says how to change one)."""

    __slots__ = ("_block_name", "_frozen")

    def __init__(self, block_name: str, values: dict[str, Any]):
        object.__setattr__(self, "_block_name", block_name)
        object.__setattr__(self, "_frozen", False)
        super().__init__(**values)

    def __setattr__(self, name: str, value: Any) -> None:
        if getattr(self, "_frozen", False):
            raise self._read_only(name)
        super().__setattr__(name, value)

    def __delattr__(self, name: str) -> None:
        if getattr(self, "_frozen", False):
            raise self._read_only(name)
        super().__delattr__(name)

    def __reduce__(self):
        """Copied and pickled whole: the values, the block's name, read-only or not."""
        return _rebuilt, (self._block_name, dict(vars(self)), self._frozen)

    def _read_only(self, name: str) -> ParameterError:
        block = self._block_name
        return ParameterError(block, name, f"cannot be changed on a built block (its ports "
                              f"and equations were derived from it); use "
                              f"diagram.set('{block}.{name}', value), which checks the value "
                              f"and builds the block again")


def freeze(parameters: Any) -> None:
    """Make ``parameters`` (a ``Parameters``) read-only; anything else is left alone."""
    if isinstance(parameters, Parameters):
        object.__setattr__(parameters, "_frozen", True)


def _rebuilt(block_name: str, values: dict[str, Any], frozen: bool) -> Parameters:
    parameters = Parameters(block_name, values)
    if frozen:
        freeze(parameters)
    return parameters
