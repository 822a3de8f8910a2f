"""The engine's core: the block contract, diagrams, settings, errors, math and methods.

Imports nothing else of cosim (a test enforces it), so a block library needs only this:

    from cosim.core import Block, Param
"""
from cosim.core.block import Block, Param, Port, Reset
from cosim.core.diagram import Diagram
from cosim.core.settings import SimulationSettings

__all__ = ["Block", "Param", "Port", "Reset", "Diagram", "SimulationSettings"]
